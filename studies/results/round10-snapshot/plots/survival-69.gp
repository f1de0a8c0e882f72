# Survival of the runs of point 69
# Written by wetsweep report; redraw with: gnuplot survival-69.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-69.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 69: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:1224]
set key outside right top Left reverse samplen 2
plot 'survival-69.dat' index 0 using 1:2 with lines lw 1.5 title "F = 0.49987 (1)", \
     'survival-69.dat' index 1 using 1:2 with lines lw 1.5 title "F = 0.50002 (1)", \
     'survival-69.dat' index 2 using 1:2 with lines lw 3 title "F = 0.50303 (1)", \
     'survival-69.dat' index 3 using 1:2 with lines lw 3 title "F = 0.504 (1)", \
     'survival-69.dat' index 4 using 1:2 with lines lw 3 title "F = 0.50531 (1)", \
     'survival-69.dat' index 5 using 1:2 with lines lw 3 title "F = 0.50967 (1)", \
     'survival-69.dat' index 6 using 1:2 with lines lw 3 title "F = 0.51852 (1)", \
     'survival-69.dat' index 7 using 1:2 with lines lw 3 title "F = 0.51998 (1)", \
     'survival-69.dat' index 8 using 1:2 with lines lw 1.5 title "F = 0.52469 (1)", \
     'survival-69.dat' index 9 using 1:2 with lines lw 1.5 title "F = 0.52661 (1)"
