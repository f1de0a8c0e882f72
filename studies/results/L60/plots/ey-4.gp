# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-4.gp
set terminal pngcairo size 1120,470 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-4.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 1,2 title "E_y(t) / N of every run  (page 4 of 4)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 31:  L 60, h 6, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.2036 [0.1989, 0.2090]" font ',10'
plot 'ey-point-31-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)', \
     'ey-point-31-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 32:  L 60, h 7, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.2201 [0.2136, 0.2279]" font ',10'
plot 'ey-point-32-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (5)', \
     'ey-point-32-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (6)'
unset multiplot
