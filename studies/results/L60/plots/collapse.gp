# Collapse: measured F_ex L against the models' predictions
# Written by wetsweep report; redraw with: gnuplot collapse.gp
set terminal pngcairo size 900,800 enhanced font 'Sans,12' linewidth 1.2
set output 'collapse.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title 'Collapse: measured F_{ex} L against the fitted models'' predictions'
set xlabel 'predicted F_{ex} L  [m g d]'
set ylabel 'measured F_{ex} L  [m g d]   (95% interval)'
set key top left Left reverse box opaque samplen 2
set size ratio -1
set xrange [4.426493531:20.45860562]
set yrange [4.426493531:20.45860562]
plot x with lines dt 2 lw 1.5 lc rgb '#555555' title 'diagonal: measured = predicted', \
     'collapse.dat' using 7:2:3:4 with yerrorbars pt 6 ps 1.3 lw 1.2 lc rgb '#FF7F0E' title "naive:  a E_{cb} + b h", \
     'collapse.dat' using 5:2:3:4 with yerrorbars pt 7 ps 1.3 lw 1.5 lc rgb '#1F77B4' title "master:  (1 + χ h / s_{cb}) ã E_{cb} + b̃ h"
