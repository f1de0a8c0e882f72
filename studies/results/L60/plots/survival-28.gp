# Survival of the runs of point 28
# Written by wetsweep report; redraw with: gnuplot survival-28.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-28.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 28: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:612]
set key outside right top Left reverse samplen 2
plot 'survival-28.dat' index 0 using 1:2 with lines lw 1.5 title "F = 0.16064 (1)", \
     'survival-28.dat' index 1 using 1:2 with lines lw 3 title "F = 0.16234 (1)", \
     'survival-28.dat' index 2 using 1:2 with lines lw 3 title "F = 0.16365 (1)", \
     'survival-28.dat' index 3 using 1:2 with lines lw 3 title "F = 0.16417 (1)", \
     'survival-28.dat' index 4 using 1:2 with lines lw 3 title "F = 0.16457 (1)", \
     'survival-28.dat' index 5 using 1:2 with lines lw 3 title "F = 0.1652 (1)", \
     'survival-28.dat' index 6 using 1:2 with lines lw 3 title "F = 0.16582 (1)", \
     'survival-28.dat' index 7 using 1:2 with lines lw 3 title "F = 0.16657 (1)", \
     'survival-28.dat' index 8 using 1:2 with lines lw 3 title "F = 0.16757 (1)", \
     'survival-28.dat' index 9 using 1:2 with lines lw 1.5 title "F = 0.16949 (1)"
