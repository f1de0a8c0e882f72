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
set title "point 8:  L 10, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.126 [1.094, 1.152]" font ',10'
plot 'ey-point-8-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-8-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 9:  L 10, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.188 [1.155, 1.216]" font ',10'
plot 'ey-point-9-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-9-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 10:  L 10, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.254 [1.225, 1.285]" font ',10'
plot 'ey-point-10-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-10-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)'
set title "point 11:  L 10, h 6, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.327 [1.292, 1.360]" font ',10'
plot 'ey-point-11-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (12)', \
     'ey-point-11-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)', \
     'ey-point-11-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 12:  L 10, h 7, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.418 [1.373, 1.455]" font ',10'
plot 'ey-point-12-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (11)', \
     'ey-point-12-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-12-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (5)'
unset multiplot
