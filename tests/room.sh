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
