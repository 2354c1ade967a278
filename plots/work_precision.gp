# Work-precision diagram of issue #6: relative error in p against median CPU
# time, log-log, one curve per method per scene, from the data file written by
# bench/work_precision (bench/run.sh). Run from the repository root:
#   gnuplot plots/work_precision.gp      -> out/figures/work_precision.png
# Columns: scene method setting cpu_seconds err_p err_lambda_theta0 err_max_Ns
#          err_interfaces runs
# scene 0..3 = parabolic_hole P=0.3, parabolic_hole P=1.9, elliptic_hole P=0.3,
# elliptic_apex P=0.3; method 0 CVODE+KINSOL, 1 march (delta = 0.1/M),
# 2 march with the paper's settings (one point).
#
# When out/data/work_precision_peer.dat exists (bench/peers/compare.py, issue
# #13), a second panel shows canopy against scipy's solve_bvp on
# parabolic_hole: max(err p, err lambda_theta0) against CPU time per case.
# Its columns: case method setting cpu_seconds err err_p err_lambda_theta0
# err_max_Ns; case 0..4 = cold P=0.01, 0.1, 0.4, 1, the 20-load sweep;
# method 0 canopy, 1 solve_bvp.
data = 'out/data/work_precision.dat'
peer = 'out/data/work_precision_peer.dat'
have_peer = system('test -s '.peer.' && echo 1 || echo 0') eq "1"
set terminal pngcairo size 1600,(have_peer ? 1600 : 800) enhanced font 'DejaVu Sans,14'
set output 'out/figures/work_precision.png'
if (have_peer) set multiplot layout 2,1
set logscale xy
set format x '10^{%L}'
set format y '10^{%L}'
set xlabel 'CPU time per solve [s] (median of repeated cold solves, 1 core)'
set ylabel 'relative error in p (reference: CVODE at rtol 10^{-12})'
set title 'Work-precision: CVODE + KINSOL against the paper''s marching scheme'
set grid xtics ytics mxtics mytics lc rgb '#dddddd'
# Outside: inside, the key hid the CVODE curves at the bottom left.
set key outside right top spacing 1.1 font ',11' box
set datafile missing 'nan'
name(s) = s == 0 ? 'parabolic\_hole P=0.3' : s == 1 ? 'parabolic\_hole P=1.9' : \
          s == 2 ? 'elliptic\_hole P=0.3' : 'elliptic\_apex P=0.3'
colors = '#1b6ca8 #d1495b #2e933c #8e5ea2'
pick(s, m) = (int($1) == s && int($2) == m && $5 > 0) ? $5 : 1/0
# scenes present in the data
stats data using 1 nooutput
last = int(STATS_max)
plot for [s=0:last] data using 4:(pick(s, 0)) with linespoints lw 2 pt 7 ps 1.2 \
         lc rgb word(colors, s + 1) title 'CVODE+KINSOL, '.name(s), \
     for [s=0:last] data using 4:(pick(s, 1)) with linespoints lw 2 dt 2 pt 5 ps 1.2 \
         lc rgb word(colors, s + 1) title 'march, '.name(s), \
     for [s=0:last] data using 4:(pick(s, 2)) with points pt 9 ps 2.5 \
         lc rgb word(colors, s + 1) title 'march, paper settings, '.name(s)

if (have_peer) {
    set title 'canopy (CVODE + KINSOL, rtol 10^{-3}...10^{-11}) against scipy solve\_bvp (tol 10^{-3}...10^{-8}), parabolic\_hole'
    set xlabel 'CPU time per solve or per 20-load sweep [s]'
    set ylabel 'max(err p, err {/Symbol l}_{/Symbol q}0) (reference: canopy at rtol 10^{-12})'
    cname(c) = c == 0 ? 'cold P=0.01' : c == 1 ? 'cold P=0.1' : c == 2 ? 'cold P=0.4' : \
               c == 3 ? 'cold P=1' : '20-load sweep'
    pcolors = '#1b6ca8 #d1495b #2e933c #8e5ea2 #e07a1f'
    ppick(c, m) = (int($1) == c && int($2) == m && $5 > 0) ? $5 : 1/0
    plot for [c=0:4] peer using 4:(ppick(c, 0)) with linespoints lw 2 pt 7 ps 1.2 \
             lc rgb word(pcolors, c + 1) title 'canopy, '.cname(c), \
         for [c=0:4] peer using 4:(ppick(c, 1)) with linespoints lw 2 dt 2 pt 4 ps 1.4 \
             lc rgb word(pcolors, c + 1) title 'solve\_bvp, '.cname(c)
    unset multiplot
}
