# Survival of the runs of point 50
# Written by wetsweep report; redraw with: gnuplot survival-50.gp
set terminal pngcairo size 900,560 enhanced font 'Sans,12' linewidth 1.2
set output 'survival-50.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Point 50: runs not yet called arrested"
set xlabel 't'
set ylabel 'fraction not yet arrested'
set yrange [-0.02:1.05]
set xrange [0:306]
set key outside right top Left reverse samplen 2
plot 'survival-50.dat' index 0 using 1:2 with lines lw 1.5 title "F = 1.5347 (1)", \
     'survival-50.dat' index 1 using 1:2 with lines lw 1.5 title "F = 1.5417 (1)", \
     'survival-50.dat' index 2 using 1:2 with lines lw 3 title "F = 1.5548 (1)", \
     'survival-50.dat' index 3 using 1:2 with lines lw 3 title "F = 1.5586 (1)", \
     'survival-50.dat' index 4 using 1:2 with lines lw 3 title "F = 1.574 (1)", \
     'survival-50.dat' index 5 using 1:2 with lines lw 3 title "F = 1.5779 (1)", \
     'survival-50.dat' index 6 using 1:2 with lines lw 3 title "F = 1.5852 (1)", \
     'survival-50.dat' index 7 using 1:2 with lines lw 3 title "F = 1.6018 (1)", \
     'survival-50.dat' index 8 using 1:2 with lines lw 3 title "F = 1.6112 (1)", \
     'survival-50.dat' index 9 using 1:2 with lines lw 1.5 title "F = 1.6229 (1)"
