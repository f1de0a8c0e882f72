# Survival of the runs of point 4
# Written by wetsweep report; redraw with: gnuplot survival-4.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-4.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 4: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:612]
set key outside right top Left reverse samplen 2
plot 'survival-4.dat' index 0 using 1:2 with lines lw 3 title "F = 0.41297 (1)", \
     'survival-4.dat' index 1 using 1:2 with lines lw 3 title "F = 0.41406 (1)", \
     'survival-4.dat' index 2 using 1:2 with lines lw 3 title "F = 0.41513 (1)", \
     'survival-4.dat' index 3 using 1:2 with lines lw 3 title "F = 0.41539 (1)", \
     'survival-4.dat' index 4 using 1:2 with lines lw 3 title "F = 0.41564 (1)", \
     'survival-4.dat' index 5 using 1:2 with lines lw 3 title "F = 0.41894 (1)", \
     'survival-4.dat' index 6 using 1:2 with lines lw 3 title "F = 0.41923 (1)", \
     'survival-4.dat' index 7 using 1:2 with lines lw 3 title "F = 0.41989 (1)", \
     'survival-4.dat' index 8 using 1:2 with lines lw 3 title "F = 0.42049 (1)", \
     'survival-4.dat' index 9 using 1:2 with lines lw 3 title "F = 0.42132 (1)"
