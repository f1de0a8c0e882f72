# Survival of the runs of point 25
# Written by wetsweep report; redraw with: gnuplot survival-25.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-25.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 25: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:306]
set key outside right top Left reverse samplen 2
plot 'survival-25.dat' index 0 using 1:2 with lines lw 1.5 title "F = 0.0525 (1)", \
     'survival-25.dat' index 1 using 1:2 with lines lw 1.5 title "F = 0.105 (1)", \
     'survival-25.dat' index 2 using 1:2 with lines lw 1.5 title "F = 0.14415 (1)", \
     'survival-25.dat' index 3 using 1:2 with lines lw 1.5 title "F = 0.14462 (1)", \
     'survival-25.dat' index 4 using 1:2 with lines lw 1.5 title "F = 0.158 (1)", \
     'survival-25.dat' index 5 using 1:2 with lines lw 1.5 title "F = 0.16949 (1)", \
     'survival-25.dat' index 6 using 1:2 with lines lw 1.5 title "F = 0.21 (1)", \
     'survival-25.dat' index 7 using 1:2 with lines lw 1.5 title "F = 0.42 (1)"
