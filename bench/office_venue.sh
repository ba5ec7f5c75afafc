#!/bin/sh
# Write a venue.ini for ../shared/scenes/office-renderpark with 50 luminaires: a 5 x 10
# grid under the 2.8 m ceiling (z up) -- downlights, spots aimed at the desk and walls,
# a few warm and cool ones so the bake runs three channels.
# Usage: bench/office_venue.sh SHARED_DIR OUT.ini
set -eu
shared=$1; out=$2
{
  echo "[venue]"
  echo "name = office (RenderPark simple-office)"
  echo "model = $(cd "$shared/scenes/office-renderpark" && pwd)/office2.obj"
  echo "unit = m"
  echo "up = z"
  echo "[bake]"
  echo "spacing = 0.178"
  echo "rays = 1000"
  echo "bounces = auto"
  n=0
  for i in 0 1 2 3 4; do
    for j in 0 1 2 3 4 5 6 7 8 9; do
      x=$(awk "BEGIN{printf \"%.3f\", 0.4 + 0.8 * $i}")
      y=$(awk "BEGIN{printf \"%.3f\", 0.3 + 0.57 * $j}")
      echo "[luminaire L$n]"
      case $((n % 5)) in
        0|1) echo "type = lambertian"; echo "intensity = 800" ;;
        2) echo "type = spot"; echo "intensity = 4000"; echo "beam = 30"
           echo "aim = $x, $y, 0" ;;
        3) echo "type = spot"; echo "intensity = 3000"; echo "beam = 40"; echo "field = 60"
           echo "aim = 2, 2.8, 0.75" ;;
        4) echo "type = isotropic"; echo "flux = 1500" ;;
      esac
      echo "position = $x, $y, 2.6"
      [ $((n % 7)) -eq 0 ] && echo "color = 1, 0.85, 0.7"
      [ $((n % 7)) -ne 0 ] && [ $((n % 11)) -eq 0 ] && echo "color = 0.8, 0.9, 1.1"
      echo "register = $n"
      n=$((n + 1))
    done
  done
} >"$out"
