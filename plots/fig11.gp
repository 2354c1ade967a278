# Fig. 11: undeformed and deformed meridians of the nearly ideal elliptic canopy
# without a hole (N_cr = −0.002) at P = 0.1, 0.3 and 0.4; × marks the wrinkle-zone
# boundaries.
load plotdir . '/common.gp'
set title 'Fig. 11: elliptic canopy without a hole, N_{cr} = −0.002'
set xlabel L_r
set ylabel L_z
set size ratio -1
set key outside right top
loads = '0.1 0.3 0.4'
cmd = ''; missing = ''
first = ''
do for [i = 1:words(loads)] {
    f = dat('apex_P' . word(loads, i))
    if (first eq '' && has(f)) { first = f }
}
if (first ne '') { cmd = add(first, "u 3:2 w l ls 9 t 'undeformed'") }
mk = 0
do for [i = 1:words(loads)] {
    f = dat('apex_P' . word(loads, i))
    cmd = add(f, sprintf("u 5:4 w l ls %d t 'P = %s'", i, word(loads, i)))
    missing = miss(f, 'P = ' . word(loads, i))
}
do for [i = 1:words(loads)] {
    f = dat('apex_P' . word(loads, i))
    if (wrinkled(f)) {
        cmd = add(f, "u (wz_x(5)):4 w p ls 10 " . (mk ? "notitle" : "t 'wrinkle-zone boundary'"))
        mk = 1
    }
}
eval(panel(cmd))
