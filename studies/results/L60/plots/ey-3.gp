# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-3.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-3.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run  (page 3 of 4)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 20:  L 60, h 5, E_{cb} 0.28125, s_{cb} 0.046875\nF_{ex} = 0.1730 [0.1686, 0.1786]" font ',10'
plot 'ey-point-20-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)', \
     'ey-point-20-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (7)'
set title "point 22:  L 60, h 5, E_{cb} 0.5625, s_{cb} 0.09375\nF_{ex} = 0.2422 [0.2379, 0.2478]" font ',10'
plot 'ey-point-22-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (1)', \
     'ey-point-22-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-22-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (5)'
set title "point 23:  L 60, h 5, E_{cb} 0.75, s_{cb} 0.125\nF_{ex} = 0.2834 [0.2774, 0.2921]" font ',10'
plot 'ey-point-23-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (2)', \
     'ey-point-23-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)', \
     'ey-point-23-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (4)'
set title "point 24:  L 60, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.1386 [0.1358, 0.1426]" font ',10'
plot 'ey-point-24-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (6)', \
     'ey-point-24-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-24-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 25:  L 60, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1646 [0.1605, 0.1697]" font ',10'
plot 'ey-point-25-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-25-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (6)'
set title "point 26:  L 60, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1826 [0.1789, 0.1890]" font ',10'
plot 'ey-point-26-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)', \
     'ey-point-26-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (10)'
set title "point 28:  L 60, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1650 [0.1609, 0.1702]" font ',10'
plot 'ey-point-28-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (18)', \
     'ey-point-28-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (8)'
set title "point 29:  L 60, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1843 [0.1794, 0.1894]" font ',10'
plot 'ey-point-29-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (1)', \
     'ey-point-29-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (16)', \
     'ey-point-29-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (5)'
set title "point 30:  L 60, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1897 [0.1856, 0.1996]" font ',10'
plot 'ey-point-30-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)', \
     'ey-point-30-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (5)'
unset multiplot
