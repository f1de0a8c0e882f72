# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-2.gp
set terminal pngcairo size 1680,900 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-2.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 2,3 title "E_y(t) / N of every run  (page 2 of 2)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 32:  L 10, h 5, E_{cb} 0.5, s_{cb} 0.0625\nF_{ex} = 1.528 [1.485, 1.563]" font ',10'
plot 'ey-point-32-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-32-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
set title "point 33:  L 10, h 5, E_{cb} 0.6, s_{cb} 0.0625\nF_{ex} = 1.745 [1.707, 1.787]" font ',10'
plot 'ey-point-33-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-33-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)'
set title "point 34:  L 10, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.940 [0.916, 0.968]" font ',10'
plot 'ey-point-34-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (13)', \
     'ey-point-34-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (13)'
set title "point 35:  L 10, h 5, E_{cb} 0.28125, s_{cb} 0.046875\nF_{ex} = 1.097 [1.074, 1.121]" font ',10'
plot 'ey-point-35-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-35-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-35-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 36:  L 10, h 5, E_{cb} 0.5625, s_{cb} 0.09375\nF_{ex} = 1.569 [1.532, 1.621]" font ',10'
plot 'ey-point-36-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-36-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)'
set title "point 37:  L 10, h 5, E_{cb} 0.75, s_{cb} 0.125\nF_{ex} = 1.892 [1.839, 1.949]" font ',10'
plot 'ey-point-37-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-37-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
unset multiplot
