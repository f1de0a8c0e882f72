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
set title "point 30:  L 20, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.4867 [0.4715, 0.5005]" font ',10'
plot 'ey-point-30-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-30-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-30-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 31:  L 20, h 5, E_{cb} 0.28125, s_{cb} 0.046875\nF_{ex} = 0.59 [0.48, 0.90]" font ',10'
plot 'ey-point-31-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (2)', \
     'ey-point-31-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (5)', \
     'ey-point-31-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 35:  L 50, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.342 [0.216, 0.535]" font ',10'
plot 'ey-point-35-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (1)', \
     'ey-point-35-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (2)', \
     'ey-point-35-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 36:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6474 [0.6412, 0.6537]" font ',10'
plot 'ey-point-36-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (17)', \
     'ey-point-36-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-36-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (3)'
set title "point 39:  L 10, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.141 [1.114, 1.176]" font ',10'
plot 'ey-point-39-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-39-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)', \
     'ey-point-39-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 40:  L 10, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.200 [1.170, 1.231]" font ',10'
plot 'ey-point-40-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-40-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)'
set title "point 42:  L 10, h 6, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.319 [1.290, 1.352]" font ',10'
plot 'ey-point-42-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (11)', \
     'ey-point-42-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)'
set title "point 43:  L 10, h 7, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.413 [1.382, 1.452]" font ',10'
plot 'ey-point-43-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-43-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
set title "point 44:  L 10, h 5, E_{cb} 0.1, s_{cb} 0.0625\nF_{ex} = 0.5910 [0.5736, 0.6077]" font ',10'
plot 'ey-point-44-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (23)', \
     'ey-point-44-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (21)', \
     'ey-point-44-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (4)'
unset multiplot
