# Survival of the runs of point 2
# Written by wetsweep report; redraw with: gnuplot survival-2.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-2.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 2: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:306]
set key outside right top Left reverse samplen 2
plot 'survival-2.dat' index 0 using 1:2 with lines lw 3 title "F = 0.38752 (1)", \
     'survival-2.dat' index 1 using 1:2 with lines lw 3 title "F = 0.38903 (1)", \
     'survival-2.dat' index 2 using 1:2 with lines lw 3 title "F = 0.39032 (1)", \
     'survival-2.dat' index 3 using 1:2 with lines lw 3 title "F = 0.39106 (1)", \
     'survival-2.dat' index 4 using 1:2 with lines lw 3 title "F = 0.39156 (1)", \
     'survival-2.dat' index 5 using 1:2 with lines lw 3 title "F = 0.39193 (1)", \
     'survival-2.dat' index 6 using 1:2 with lines lw 3 title "F = 0.39393 (1)", \
     'survival-2.dat' index 7 using 1:2 with lines lw 3 title "F = 0.39501 (1)", \
     'survival-2.dat' index 8 using 1:2 with lines lw 3 title "F = 0.3962 (1)", \
     'survival-2.dat' index 9 using 1:2 with lines lw 3 title "F = 0.40038 (1)"
