# Fig. 8: undeformed and deformed meridians of the ideal parabolic canopy with a
# hole at P = 0.01, 0.3 and 1.9; × marks the wrinkle-zone boundaries.
load plotdir . '/common.gp'
set title 'Fig. 8: parabolic canopy with a hole, ideal membrane'
set xlabel L_r
set ylabel L_z
set size ratio -1
set key outside right top
loads = '0.01 0.3 1.9'
cmd = ''; missing = ''
first = ''
do for [i = 1:words(loads)] {
    f = dat('parabolic_P' . word(loads, i) . '_Ncr0')
    if (first eq '' && has(f)) { first = f }
}
if (first ne '') { cmd = add(first, "u 3:2 w l ls 9 t 'undeformed'") }
do for [i = 1:words(loads)] {
    f = dat('parabolic_P' . word(loads, i) . '_Ncr0')
    cmd = add(f, sprintf("u 5:4 w l ls %d t 'P = %s'", i, word(loads, i)))
    missing = miss(f, 'P = ' . word(loads, i))
}
mk = 0
do for [i = 1:words(loads)] {
    f = dat('parabolic_P' . word(loads, i) . '_Ncr0')
    if (wrinkled(f)) {
        cmd = add(f, "u (wz_x(5)):4 w p ls 10 " . (mk ? "notitle" : "t 'wrinkle-zone boundary'"))
        mk = 1
    }
}
eval(panel(cmd))
