# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-3.gp
set terminal pngcairo size 1120,900 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-3.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 2,2 title "E_y(t) / N of every run  (page 3 of 3)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 20:  L 60, h 5, E_{cb} 0.28125, s_{cb} 0.046875\nF_{ex} = 0.1721 [0.1603, 0.1781]" font ',10'
plot 'ey-point-20-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (5)', \
     'ey-point-20-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (7)'
set title "point 24:  L 60, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.1386 [0.1358, 0.1426]" font ',10'
plot 'ey-point-24-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (5)', \
     'ey-point-24-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-24-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 25:  L 60, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.105 [0.000, 0.210]" font ',10'
plot 'ey-point-25-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
unset multiplot
