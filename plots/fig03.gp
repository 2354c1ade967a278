# Fig. 3: the ring reaction R as a function of the trial pressure p̃ (ideal
# elliptic canopy with a hole, P = 0.1): the computed points, the least-squares
# line through them (gnuplot's stats), and eq. (33)'s line R = P + π(r_E² − r_0²)p̃ with P, r_0, r_E
# from fig03_geometry.dat (written by plots/paper.sh from the profile).
load plotdir . '/common.gp'
f = dat('fig03_reaction')
g = dat('fig03_geometry')
set title 'Fig. 3: reaction R vs trial pressure p̃ (elliptic canopy with a hole, ideal)'
set xlabel 'trial pressure p̃'
set ylabel 'reaction R'
set key top right
set xzeroaxis lt -1 lw 1
cmd = ''; missing = ''
missing = miss(f, 'reaction points'); missing = miss(g, 'geometry')
if (has(g)) {
    stats g using 1 name 'G_P' nooutput
    stats g using 2 name 'G_r0' nooutput
    stats g using 3 name 'G_rE' nooutput
    P0 = G_P_mean; r0 = G_r0_mean; rE = G_rE_mean
    eq33(p) = P0 + pi * (rE**2 - r0**2) * p
    set label 1 sprintf('P = %g,  r_0 = %.4g,  r_E = %.4g', P0, r0, rE) at graph 0.03, graph 0.10
}
if (has(f)) {
    stats f using 1:2 name 'F' nooutput
    a = F_intercept; b = F_slope
    lsq(p) = a + b * p
    set xrange [F_min_x - 0.1 * (F_max_x - F_min_x) : F_max_x + 0.1 * (F_max_x - F_min_x)]
    set label 2 sprintf('fit: R = %.4g %+.4g p̃;  eq. (33) slope π(r_E² − r_0²) = %.4g', a, b, \
        has(g) ? pi * (rE**2 - r0**2) : NaN) at graph 0.03, graph 0.05
    cmd = sprintf("lsq(x) w l ls 1 t 'least-squares line through the points'")
}
if (has(g) && has(f)) {
    cmd = cmd . ", eq33(x) w l ls 6 t 'eq. (33): R = P + π(r_E² − r_0²) p̃'"
}
cmd = add(f, "u 1:2 w p pt 7 ps 2 lc rgb '#000000' t 'computed R(p̃)'")

eval(panel(cmd))
