# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-1.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 19:  L 60, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.1455 [0.1427, 0.1498]" font ',10'
plot 'ey-point-19-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (5)', \
     'ey-point-19-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-19-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (3)'
set title "point 20:  L 60, h 5, E_{cb} 0.28125, s_{cb} 0.046875\nF_{ex} = 0.1730 [0.1686, 0.1786]" font ',10'
plot 'ey-point-20-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)', \
     'ey-point-20-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (7)'
set title "point 21:  L 60, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1978 [0.1944, 0.2015]" font ',10'
plot 'ey-point-21-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (15)', \
     'ey-point-21-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (11)'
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
set title "point 33:  L 20, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.4711 [0.4595, 0.4850]" font ',10'
plot 'ey-point-33-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (14)', \
     'ey-point-33-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (19)', \
     'ey-point-33-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 34:  L 20, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.4849 [0.4733, 0.5006]" font ',10'
plot 'ey-point-34-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (6)', \
     'ey-point-34-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (13)', \
     'ey-point-34-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
unset multiplot
