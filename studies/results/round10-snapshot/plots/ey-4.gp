# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-4.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-4.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run  (page 4 of 5)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 34:  L 20, h 5, E_{cb} 0.75, s_{cb} 0.125\nF_{ex} = 0.912 [0.890, 0.932]" font ',10'
plot 'ey-point-34-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-34-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)', \
     'ey-point-34-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 83:  L 20, h 5, E_{cb} 0.6, s_{cb} 0.0625\nF_{ex} = 0.899 [0.881, 0.923]" font ',10'
plot 'ey-point-83-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-83-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)', \
     'ey-point-83-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 84:  L 20, h 5, E_{cb} 0.75, s_{cb} 0.125\nF_{ex} = 0.902 [0.880, 0.926]" font ',10'
plot 'ey-point-84-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-84-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)'
set title "point 35:  L 50, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.256 [0.236, 0.305]" font ',10'
plot 'ey-point-35-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (4)', \
     'ey-point-35-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)', \
     'ey-point-35-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (12)'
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
unset multiplot
