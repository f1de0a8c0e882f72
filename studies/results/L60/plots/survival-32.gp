# Survival of the runs of point 32
# Written by wetsweep report; redraw with: gnuplot survival-32.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-32.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 32: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:306]
set key outside right top Left reverse samplen 2
plot 'survival-32.dat' index 0 using 1:2 with lines lw 1.5 title "F = 0.19676 (1)", \
     'survival-32.dat' index 1 using 1:2 with lines lw 3 title "F = 0.21708 (1)", \
     'survival-32.dat' index 2 using 1:2 with lines lw 3 title "F = 0.21711 (1)", \
     'survival-32.dat' index 3 using 1:2 with lines lw 3 title "F = 0.21745 (1)", \
     'survival-32.dat' index 4 using 1:2 with lines lw 3 title "F = 0.2182 (1)", \
     'survival-32.dat' index 5 using 1:2 with lines lw 3 title "F = 0.22 (1)", \
     'survival-32.dat' index 6 using 1:2 with lines lw 3 title "F = 0.22048 (1)", \
     'survival-32.dat' index 7 using 1:2 with lines lw 1.5 title "F = 0.22758 (1)", \
     'survival-32.dat' index 8 using 1:2 with lines lw 1.5 title "F = 0.232 (1)", \
     'survival-32.dat' index 9 using 1:2 with lines lw 1.5 title "F = 0.24198 (1)"
