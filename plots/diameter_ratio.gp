# Inflated radius of the flat canopy (radius R = 1, vent 0.1, E h = 1000,
# ideal membrane, P = 1) against the cord length: canopy sweep --vary
# cords.length (table diameter_flat_L: L in column 1, max_rbar in 11, the
# skirt hoop stretch in 4) and Taylor's limit (plots/taylor.c, table
# taylor_diameter: L/(2R) in 2, R in 3, max_rbar in 6, rbar0 in 9).
load plotdir . '/common.gp'
f = dat('diameter_flat_L')
t = dat('taylor_diameter')
R = 1
if (has(t)) { stats t u 3 nooutput; R = STATS_max }
set title 'Flat canopy (vent 0.1 R, P = 1): inflated and skirt radius vs cord length'
set xlabel 'L / (2R)'
set ylabel 'radius / R'
set key bottom right
set xrange [0.45:2.55]
cmd = ''; missing = ''
cmd = add(t, "u 2:($6 / $3) w l ls 1 lw 1.5 t 'inflated radius max r̄ / R, Taylor''s limit'")
cmd = add(f, "u ($1 / (2 * R)):($11 / R) w p ls 1 pt 6 ps 1.4 t '... canopy, E h = 1000'")
cmd = add(t, "u 2:($9 / $3) w l ls 2 lw 1.5 t 'skirt radius r̄_C / R, Taylor''s limit'")
cmd = add(f, "u ($1 / (2 * R)):4 w p ls 2 pt 4 ps 1.2 t '... canopy, E h = 1000'")
missing = miss(f, 'the cord-length sweep'); missing = miss(t, 'Taylor''s curve')
eval(panel(cmd))
