# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-5.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-5.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run  (page 5 of 5)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 44:  L 10, h 5, E_{cb} 0.1, s_{cb} 0.0625\nF_{ex} = 0.5910 [0.5736, 0.6077]" font ',10'
plot 'ey-point-44-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (23)', \
     'ey-point-44-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (21)', \
     'ey-point-44-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (4)'
set title "point 45:  L 10, h 5, E_{cb} 0.225, s_{cb} 0.0625\nF_{ex} = 0.914 [0.883, 0.933]" font ',10'
plot 'ey-point-45-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (12)', \
     'ey-point-45-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
set title "point 46:  L 10, h 5, E_{cb} 0.5, s_{cb} 0.0625\nF_{ex} = 1.530 [1.498, 1.579]" font ',10'
plot 'ey-point-46-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-46-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)'
set title "point 47:  L 10, h 5, E_{cb} 0.6, s_{cb} 0.0625\nF_{ex} = 1.756 [1.718, 1.816]" font ',10'
plot 'ey-point-47-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (7)', \
     'ey-point-47-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)', \
     'ey-point-47-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 48:  L 10, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.942 [0.914, 0.963]" font ',10'
plot 'ey-point-48-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (11)', \
     'ey-point-48-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)'
set title "point 49:  L 10, h 5, E_{cb} 0.28125, s_{cb} 0.046875\nF_{ex} = 1.096 [1.071, 1.135]" font ',10'
plot 'ey-point-49-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (7)', \
     'ey-point-49-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)'
set title "point 50:  L 10, h 5, E_{cb} 0.5625, s_{cb} 0.09375\nF_{ex} = 1.583 [1.550, 1.627]" font ',10'
plot 'ey-point-50-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-50-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)', \
     'ey-point-50-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 51:  L 10, h 5, E_{cb} 0.75, s_{cb} 0.125\nF_{ex} = 1.899 [1.854, 1.950]" font ',10'
plot 'ey-point-51-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-51-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)', \
     'ey-point-51-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
unset multiplot
