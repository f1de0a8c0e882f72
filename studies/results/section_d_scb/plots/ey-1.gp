# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-1.gp
set terminal pngcairo size 1680,900 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 2,3 title "E_y(t) / N of every run" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 18:  L 10, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.940 [0.916, 0.968]" font ',10'
plot 'ey-point-18-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (13)', \
     'ey-point-18-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (13)'
set title "point 19:  L 10, h 5, E_{cb} 0.28125, s_{cb} 0.046875\nF_{ex} = 1.097 [1.074, 1.121]" font ',10'
plot 'ey-point-19-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-19-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-19-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 20:  L 10, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.254 [1.225, 1.285]" font ',10'
plot 'ey-point-20-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-20-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)'
set title "point 21:  L 10, h 5, E_{cb} 0.5625, s_{cb} 0.09375\nF_{ex} = 1.569 [1.532, 1.621]" font ',10'
plot 'ey-point-21-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-21-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)'
set title "point 22:  L 10, h 5, E_{cb} 0.75, s_{cb} 0.125\nF_{ex} = 1.892 [1.839, 1.949]" font ',10'
plot 'ey-point-22-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-22-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
unset multiplot
