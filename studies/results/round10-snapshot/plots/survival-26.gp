# Survival of the runs of point 26
# Written by wetsweep report; redraw with: gnuplot survival-26.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-26.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 26: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:306]
set key outside right top Left reverse samplen 2
plot 'survival-26.dat' index 0 using 1:2 with lines lw 3 title "F = 0.43524 (1)", \
     'survival-26.dat' index 1 using 1:2 with lines lw 3 title "F = 0.43745 (1)", \
     'survival-26.dat' index 2 using 1:2 with lines lw 3 title "F = 0.43784 (1)", \
     'survival-26.dat' index 3 using 1:2 with lines lw 3 title "F = 0.43819 (1)", \
     'survival-26.dat' index 4 using 1:2 with lines lw 3 title "F = 0.43915 (1)", \
     'survival-26.dat' index 5 using 1:2 with lines lw 3 title "F = 0.43946 (1)", \
     'survival-26.dat' index 6 using 1:2 with lines lw 3 title "F = 0.4402 (1)", \
     'survival-26.dat' index 7 using 1:2 with lines lw 3 title "F = 0.44029 (1)", \
     'survival-26.dat' index 8 using 1:2 with lines lw 3 title "F = 0.44051 (1)", \
     'survival-26.dat' index 9 using 1:2 with lines lw 3 title "F = 0.44225 (1)"
