# Survival of the runs of point 1
# Written by wetsweep report; redraw with: gnuplot survival-1.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 1: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:306]
set key outside right top Left reverse samplen 2
plot 'survival-1.dat' index 0 using 1:2 with lines lw 1.5 title "F = 1.2178 (1)", \
     'survival-1.dat' index 1 using 1:2 with lines lw 1.5 title "F = 1.2298 (1)", \
     'survival-1.dat' index 2 using 1:2 with lines lw 1.5 title "F = 1.2467 (1)", \
     'survival-1.dat' index 3 using 1:2 with lines lw 3 title "F = 1.2565 (1)", \
     'survival-1.dat' index 4 using 1:2 with lines lw 3 title "F = 1.26 (1)", \
     'survival-1.dat' index 5 using 1:2 with lines lw 3 title "F = 1.2641 (1)", \
     'survival-1.dat' index 6 using 1:2 with lines lw 3 title "F = 1.2747 (1)", \
     'survival-1.dat' index 7 using 1:2 with lines lw 3 title "F = 1.3 (1)", \
     'survival-1.dat' index 8 using 1:2 with lines lw 1.5 title "F = 1.336 (1)", \
     'survival-1.dat' index 9 using 1:2 with lines lw 1.5 title "F = 1.3487 (1)"
