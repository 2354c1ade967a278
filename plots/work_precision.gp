# Work-precision diagram of issue #6: relative error in p against median CPU
# time, log-log, one curve per method per scene, from the data file written by
# bench/work_precision (bench/run.sh). Run from the repository root:
#   gnuplot plots/work_precision.gp      -> out/figures/work_precision.png
# Columns: scene method setting cpu_seconds err_p err_lambda_theta0 err_max_Ns
#          err_interfaces runs
# scene 0..3 = parabolic_hole P=0.3, parabolic_hole P=1.9, elliptic_hole P=0.3,
# elliptic_apex P=0.3; method 0 CVODE+KINSOL, 1 march (delta = 0.1/M),
# 2 march with the paper's settings (one point).
data = 'out/data/work_precision.dat'
set terminal pngcairo size 1600,800 enhanced font 'DejaVu Sans,14'
set output 'out/figures/work_precision.png'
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
