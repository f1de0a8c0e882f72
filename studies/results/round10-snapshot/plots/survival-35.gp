# Survival of the runs of point 35
# Written by wetsweep report; redraw with: gnuplot survival-35.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-35.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 35: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:612]
set key outside right top Left reverse samplen 2
plot 'survival-35.dat' index 0 using 1:2 with lines lw 1.5 title "F = 0.23132 (1)", \
     'survival-35.dat' index 1 using 1:2 with lines lw 1.5 title "F = 0.23201 (1)", \
     'survival-35.dat' index 2 using 1:2 with lines lw 1.5 title "F = 0.23234 (1)", \
     'survival-35.dat' index 3 using 1:2 with lines lw 1.5 title "F = 0.23518 (1)", \
     'survival-35.dat' index 4 using 1:2 with lines lw 1.5 title "F = 0.24609 (1)", \
     'survival-35.dat' index 5 using 1:2 with lines lw 3 title "F = 0.252 (2)", \
     'survival-35.dat' index 6 using 1:2 with lines lw 3 title "F = 0.26081 (1)", \
     'survival-35.dat' index 7 using 1:2 with lines lw 1.5 title "F = 0.26743 (1)", \
     'survival-35.dat' index 8 using 1:2 with lines lw 1.5 title "F = 0.27421 (1)", \
     'survival-35.dat' index 9 using 1:2 with lines lw 1.5 title "F = 0.28117 (1)"
