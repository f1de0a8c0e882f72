# Survival of the runs of point 84
# Written by wetsweep report; redraw with: gnuplot survival-84.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-84.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 84: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:306]
set key outside right top Left reverse samplen 2
plot 'survival-84.dat' index 0 using 1:2 with lines lw 1.5 title "F = 0.87445 (1)", \
     'survival-84.dat' index 1 using 1:2 with lines lw 1.5 title "F = 0.87526 (1)", \
     'survival-84.dat' index 2 using 1:2 with lines lw 1.5 title "F = 0.87951 (1)", \
     'survival-84.dat' index 3 using 1:2 with lines lw 3 title "F = 0.89407 (1)", \
     'survival-84.dat' index 4 using 1:2 with lines lw 3 title "F = 0.89515 (1)", \
     'survival-84.dat' index 5 using 1:2 with lines lw 3 title "F = 0.89774 (1)", \
     'survival-84.dat' index 6 using 1:2 with lines lw 3 title "F = 0.89814 (1)", \
     'survival-84.dat' index 7 using 1:2 with lines lw 3 title "F = 0.9052 (1)", \
     'survival-84.dat' index 8 using 1:2 with lines lw 3 title "F = 0.91824 (1)", \
     'survival-84.dat' index 9 using 1:2 with lines lw 1.5 title "F = 0.93199 (1)"
