# Shared settings of the figure scripts plots/figNN.gp (loaded by each).
# plots/paper.sh sets, with gnuplot -e:
#   plotdir  this directory      datadir  the data tables (OUTDIR/data)
#   outfile  the figure to write fmt      png (pngcairo), svg or pdf (pdfcairo)
# A script sets `tall = 1` before loading this file for a 3x2 panel figure.
# No data values live here or in the figure scripts: they read datadir's tables.

if (!exists("fmt")) fmt = 'png'
if (!exists("tall")) tall = 0
if (!exists("datadir")) datadir = 'out/data'
set encoding utf8
W = tall ? 1100 : 1000
H = tall ? 1000 : 700
if (fmt eq 'svg') {
    set terminal svg size W, H enhanced dynamic font 'Sans,15' linewidth 1.5 background '#ffffff'
} else {
    if (fmt eq 'pdf') {
        set terminal pdfcairo size (W / 100.0), (H / 100.0) enhanced font 'Sans,11' linewidth 1.5
    } else {
        set terminal pngcairo size W, H enhanced font 'Sans,14' linewidth 1.5
    }
}
set output outfile

# File helpers: dat('name') is the table datadir/name.dat; has(f) is 1 when f
# holds at least one data row (a failed solve leaves no file or only comments).
dat(name) = datadir . '/' . name . '.dat'
has(f) = system(sprintf("grep -qsv '^#' '%s' && echo 1 || echo 0", f)) eq '1'

# Axis labels with the paper's symbols.
L_s = 's'
L_P = 'P'
L_z = 'z, z̄'
L_r = 'r, r̄'
L_Ns = 'N_s'
L_Nt = 'N_θ'
L_ls = 'λ_s'
L_lt = 'λ_θ'
L_N = 'N_s, N_θ'
L_l = 'λ_s, λ_θ'

# Line styles: 1-4 for the curves of one figure, 9 the undeformed meridian,
# 10 the × marks at the wrinkle-zone boundaries.
set style line 1 lc rgb '#0060ad' lw 2 dt 1
set style line 2 lc rgb '#dd181f' lw 2 dt 1
set style line 3 lc rgb '#00a040' lw 2 dt 1
set style line 4 lc rgb '#9030c0' lw 2 dt 1
set style line 5 lc rgb '#0060ad' lw 2 dt 2
set style line 6 lc rgb '#dd181f' lw 2 dt 2
set style line 7 lc rgb '#00a040' lw 2 dt 2
set style line 9 lc rgb '#707070' lw 2 dt (6, 4)
set style line 10 lc rgb '#000000' pt 2 ps 2.5 lw 2
set grid lc rgb '#d8d8d8'
set key box opaque samplen 3 spacing 1.2

# Wrinkle-zone boundaries of a profile (the × marks): the value of column cx
# on the rows where the wrinkled column (11) changes, NaN elsewhere. The profile
# has two rows at each zone interface, so each boundary is marked once.
wz_x(cx) = (wz_chg = (column(0) > 0 && column(11) != wz_prev), wz_prev = column(11), \
            wz_chg ? column(cx) : NaN)
wz_prev = -1

# Building a plot from the tables that exist: start each panel with
#   cmd = ''; missing = ''
# add each curve with
#   cmd = add(file, "using ... with ... title '...'"); missing = miss(file, 'what')
# and draw the panel with  eval(panel(cmd))  : it lists what is missing at the
# bottom of the panel, and draws an empty frame when nothing is there.
add(f, spec) = has(f) ? sprintf("%s%s'%s' %s", cmd, (cmd eq '' ? '' : ', '), f, spec) : cmd
miss(f, what) = has(f) ? missing : missing . (missing eq '' ? '' : ', ') . what
panel(c) = sprintf("unset label 99; %s %s", \
    (missing eq '' ? 'set key on;' : sprintf("set label 99 'no solution yet: %s' at graph %s front tc rgb '#b00000'; %s", \
        missing, (c eq '' ? "0.5, graph 0.5 center" : "0.02, graph 0.05"), (c eq '' ? 'set key off;' : 'set key on;'))), \
    (c eq '' ? 'plot [0:1][0:1] NaN notitle' : 'plot ' . c))
# wrinkled(f) is 1 when the profile f has a wrinkled row (to title the × marks).
wrinkled(f) = system(sprintf("awk '!/^#/ && $11 == 1 { w = 1 } END { print w + 0 }' '%s' 2>/dev/null", f)) eq '1'
