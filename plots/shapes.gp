# The flat family (formulation.md section 8): undeformed and deformed meridians
# of the flat disk, the cone and the extended skirt (radius 1, vent 0.1, L = 2,
# ideal membrane, P = 1) at E h = 10 and 100; × marks the wrinkle-zone ends.
# The fourth panel overlays the three deformed meridians at E h = 100.
tall = 1
load plotdir . '/common.gp'
set multiplot layout 2, 2 title 'Flat-family canopies at P = 1: undeformed (dashed) and deformed meridians, × = wrinkle-zone ends' font ',16'
set xlabel L_r
set ylabel L_z
set size ratio -1
set xrange [0:1.08]
set yrange [-0.05:0.95]
set key top right
names = 'flat cone extended_skirt'
titles = 'flat disk|cone (30°)|extended skirt (0.1 at 12.5°)'
# a zone that starts at the skirt C (the first row) has its end there too
wz_first(cx) = (column(0) == 0 && column(11) == 1) ? column(cx) : NaN
do for [i = 1:3] {
    n = word(names, i)
    f10 = dat('shape_' . n . '_Eh10')
    f100 = dat('shape_' . n . '_Eh100')
    set title sprintf('(%s) %s', word('a b c', i), system(sprintf("echo '%s' | cut -d'|' -f%d", titles, i)))
    cmd = ''; missing = ''
    cmd = add(f100, "u 3:2 w l ls 9 t 'undeformed'")
    cmd = add(f10, "u 5:4 w l ls 1 t 'E h = 10'")
    cmd = add(f100, "u 5:4 w l ls 2 t 'E h = 100'")
    cmd = add(f10, "u (wz_x(5)):4 w p ls 10 t 'zone ends'")
    cmd = add(f100, "u (wz_x(5)):4 w p ls 10 notitle")
    cmd = add(f10, "u (wz_first(5)):4 w p ls 10 notitle")
    cmd = add(f100, "u (wz_first(5)):4 w p ls 10 notitle")
    missing = miss(f10, 'E h = 10'); missing = miss(f100, 'E h = 100')
    eval(panel(cmd))
}
set title '(d) the three at E h = 100'
cmd = ''; missing = ''
do for [i = 1:3] {
    n = word(names, i)
    f = dat('shape_' . n . '_Eh100')
    cmd = add(f, sprintf("u 5:4 w l ls %d t '%s'", i, system(sprintf("echo '%s' | cut -d'|' -f%d | cut -d' ' -f1-2", titles, i))))
    cmd = add(f, "u (wz_x(5)):4 w p ls 10 notitle")
    cmd = add(f, "u (wz_first(5)):4 w p ls 10 notitle")
    missing = miss(f, n)
}
eval(panel(cmd))
unset multiplot
