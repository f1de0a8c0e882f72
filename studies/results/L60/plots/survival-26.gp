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
set xrange [0:1224]
set key outside right top Left reverse samplen 2
plot 'survival-26.dat' index 0 using 1:2 with lines lw 1.5 title "F = 0.17742 (1)", \
     'survival-26.dat' index 1 using 1:2 with lines lw 1.5 title "F = 0.17823 (1)", \
     'survival-26.dat' index 2 using 1:2 with lines lw 1.5 title "F = 0.17877 (1)", \
     'survival-26.dat' index 3 using 1:2 with lines lw 1.5 title "F = 0.17883 (1)", \
     'survival-26.dat' index 4 using 1:2 with lines lw 3 title "F = 0.17979 (1)", \
     'survival-26.dat' index 5 using 1:2 with lines lw 3 title "F = 0.18248 (1)", \
     'survival-26.dat' index 6 using 1:2 with lines lw 3 title "F = 0.18451 (1)", \
     'survival-26.dat' index 7 using 1:2 with lines lw 1.5 title "F = 0.18732 (1)", \
     'survival-26.dat' index 8 using 1:2 with lines lw 1.5 title "F = 0.18781 (1)", \
     'survival-26.dat' index 9 using 1:2 with lines lw 1.5 title "F = 0.18922 (1)"
