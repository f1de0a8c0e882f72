# Survival of the runs of point 44
# Written by wetsweep report; redraw with: gnuplot survival-44.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-44.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 44: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:612]
set key outside right top Left reverse samplen 2
plot 'survival-44.dat' index 0 using 1:2 with lines lw 1.5 title "F = 0.5752 (1)", \
     'survival-44.dat' index 1 using 1:2 with lines lw 1.5 title "F = 0.57745 (1)", \
     'survival-44.dat' index 2 using 1:2 with lines lw 3 title "F = 0.58101 (1)", \
     'survival-44.dat' index 3 using 1:2 with lines lw 3 title "F = 0.59116 (1)", \
     'survival-44.dat' index 4 using 1:2 with lines lw 3 title "F = 0.59219 (1)", \
     'survival-44.dat' index 5 using 1:2 with lines lw 3 title "F = 0.59873 (1)", \
     'survival-44.dat' index 6 using 1:2 with lines lw 3 title "F = 0.60282 (1)", \
     'survival-44.dat' index 7 using 1:2 with lines lw 1.5 title "F = 0.6047 (1)", \
     'survival-44.dat' index 8 using 1:2 with lines lw 1.5 title "F = 0.60475 (1)", \
     'survival-44.dat' index 9 using 1:2 with lines lw 1.5 title "F = 0.60562 (1)"
