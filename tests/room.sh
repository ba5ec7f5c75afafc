# write_room DIR X Y Z FLOOR_RHO CEILING_RHO: a closed box room [0,X] x [0,Y] x [0,Z] (y up)
# seen from inside as DIR/room.obj + room.mtl: the floor and walls are material floor,
# the top face is material ceiling. Sourced by integration scripts that bake a room.
write_room() {
  printf 'newmtl floor\nKd %s %s %s\nnewmtl ceiling\nKd %s %s %s\n' "$5" "$5" "$5" "$6" "$6" "$6" >"$1/room.mtl"
  {
    echo "mtllib room.mtl"
    echo "v 0 0 0"; echo "v $2 0 0"; echo "v $2 0 $4"; echo "v 0 0 $4"
    echo "v 0 $3 0"; echo "v $2 $3 0"; echo "v $2 $3 $4"; echo "v 0 $3 $4"
    echo "usemtl floor"
    printf 'f 1 3 2\nf 1 4 3\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n'
    echo "usemtl ceiling"
    printf 'f 5 6 7\nf 5 7 8\n'
  } >"$1/room.obj"
}

# write_small_venue DIR: DIR/venue.ini in a 4 x 3 x 3 m room (write_room): two luminaires
# (A lambertian, B spot, registers 0 and 1), a work-plane grid "desk" and a small view
# "door"; quick to bake (tests of the commands' plumbing rather than of the light).
write_small_venue() {
  write_room "$1" 4 3 3 0.4 0.6
  cat >"$1/venue.ini" <<'INI'
[venue]
name = Fault room
model = room.obj
[material floor]
reflectance = 0.4
[material ceiling]
reflectance = 0.6
[luminaire A]
type = lambertian
position = 1, 2.9, 1.5
aim = 1, 0, 1.5
intensity = 600
register = 0
[luminaire B]
type = spot
position = 3, 2.9, 1.5
aim = 3, 0, 1.5
intensity = 3000
beam = 40
register = 1
[grid desk]
plane = 0.5,0.5 3.5,2.5
height = 0.75
spacing = 0.5
[view door]
eye = 3.8, 1.6, 2.8
target = 0.5, 0.8, 0.5
fov = 70
size = 96x54
INI
}
