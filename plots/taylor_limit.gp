# Taylor's limit (formulation.md section 8): the flat canopy (radius R = 1,
# vent 0.1, L = 2, ideal membrane, P = 1) swept in E h = 10 ... 1e5
# (canopy sweep --vary material.Eh, table taylor_flat_Eh: column 1 E h,
# 3 p, 10 top_height, 11 max_rbar) against Taylor's inextensible shape with
# zero hoop force (plots/taylor.c, table taylor_flat: R in 3, p in 5,
# max_rbar in 6, top_height in 8). (a) the values and Taylor's as lines;
# (b) |canopy − Taylor| on log-log axes with the slope 1/E h.
load plotdir . '/common.gp'
f = dat('taylor_flat_Eh')
t = dat('taylor_flat')
have_t = has(t)
if (have_t) {
    stats t u 3 nooutput; R = STATS_max
    stats t u 5 nooutput; Tp = STATS_max
    stats t u 6 nooutput; Tr = STATS_max
    stats t u 8 nooutput; Tz = STATS_max
} else { R = 1; Tp = NaN; Tr = NaN; Tz = NaN }
set multiplot layout 1, 2 title 'Flat canopy → Taylor''s limit as E h grows (P = 1, L = 2R)' font ',16'
set xlabel 'E h'
set logscale x
set format x '10^{%T}'
set xrange [8:1.25e5]
set title '(a) canopy (points) and Taylor''s values (lines)'
set ylabel 'max r̄ / R, top height z̄_E, pressure p'
set key center right
cmd = ''; missing = ''
cmd = add(f, "u 1:($11 / R) w lp ls 1 pt 7 ps 0.7 t 'max r̄ / R'")
cmd = add(f, "u 1:10 w lp ls 2 pt 5 ps 0.7 t 'top height'")
cmd = add(f, "u 1:3 w lp ls 3 pt 9 ps 0.8 t 'p'")
if (have_t) {
    cmd = cmd . sprintf(", %g w l ls 5 t 'Taylor', %g w l ls 6 notitle, %g w l ls 7 notitle", Tr / R, Tz, Tp)
}
missing = miss(f, 'the E h sweep'); missing = miss(t, 'Taylor''s shape')
eval(panel(cmd))
set title '(b) |canopy − Taylor|'
set logscale y
set format y '10^{%T}'
set ylabel 'difference'
set key top right
cmd = ''
if (have_t) {
    cmd = add(f, "u 1:(abs($11 / R - Tr / R)) w lp ls 1 pt 7 ps 0.7 t 'max r̄ / R'")
    cmd = add(f, "u 1:(abs($10 - Tz)) w lp ls 2 pt 5 ps 0.7 t 'top height'")
    cmd = add(f, "u 1:(abs($3 - Tp)) w lp ls 3 pt 9 ps 0.8 t 'p'")
    if (cmd ne '') { cmd = cmd . ", 1 / x w l ls 9 t '1 / E h (slope −1)'" }
}
eval(panel(cmd))
unset multiplot
