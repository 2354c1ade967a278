# The inflated canopy as a surface of revolution: the deformed meridian of a
# profile turned about the axis (plots/paper.sh revolve: tables
# canopy3d_parabolic_P0.4 and canopy3d_flat_Eh100, columns x y zbar
# wrinkled), wrinkle zones shaded red, taut parts blue: (a) the parabolic
# canopy with a hole at P = 0.4, (b) the flat canopy at E h = 100, P = 1.
load plotdir . '/common.gp'
set multiplot layout 1, 2 title 'Inflated canopies (red: wrinkle zones, blue: taut)' font ',16'
unset key
set view 65, 30, 1.45, 1
set view equal xyz
set xyplane at 0
set border 0
unset xtics; unset ytics; unset ztics
unset grid
set pm3d depthorder noborder
set pm3d corners2color c1
set pm3d lighting primary 0.45 specular 0.25
set palette defined (0 '#6fa8ff', 1 '#ff6a5a')
set cbrange [0:1]
unset colorbox
names = 'canopy3d_parabolic_P0.4 canopy3d_flat_Eh100'
titles = '(a) parabolic canopy with a hole, P = 0.4|(b) flat canopy, E h = 100, P = 1'
do for [i = 1:2] {
    f = dat(word(names, i))
    set title system(sprintf("echo '%s' | cut -d'|' -f%d", titles, i))
    if (has(f)) {
        splot f u 1:2:3:4 w pm3d notitle
    } else {
        set label 99 'no solution yet' at screen (i == 1 ? 0.25 : 0.75), screen 0.5 center tc rgb '#b00000'
        splot [0:1][0:1][0:1] NaN notitle
        unset label 99
    }
}
unset multiplot
