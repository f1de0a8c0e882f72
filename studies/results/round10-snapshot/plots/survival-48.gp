# Survival of the runs of point 48
# Written by wetsweep report; redraw with: gnuplot survival-48.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-48.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 48: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:306]
set key outside right top Left reverse samplen 2
plot 'survival-48.dat' index 0 using 1:2 with lines lw 1.5 title "F = 0.898 (1)", \
     'survival-48.dat' index 1 using 1:2 with lines lw 1.5 title "F = 0.91484 (1)", \
     'survival-48.dat' index 2 using 1:2 with lines lw 3 title "F = 0.93237 (1)", \
     'survival-48.dat' index 3 using 1:2 with lines lw 3 title "F = 0.9386 (1)", \
     'survival-48.dat' index 4 using 1:2 with lines lw 3 title "F = 0.94749 (1)", \
     'survival-48.dat' index 5 using 1:2 with lines lw 3 title "F = 0.95746 (1)", \
     'survival-48.dat' index 6 using 1:2 with lines lw 1.5 title "F = 0.96386 (1)", \
     'survival-48.dat' index 7 using 1:2 with lines lw 1.5 title "F = 0.97169 (1)", \
     'survival-48.dat' index 8 using 1:2 with lines lw 1.5 title "F = 0.975 (1)", \
     'survival-48.dat' index 9 using 1:2 with lines lw 1.5 title "F = 0.98242 (1)"
