# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-1.gp
set terminal pngcairo size 1120,900 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 2,2 title "E_y(t) / N of every run" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 1:  L 10, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.267 [1.238, 1.306]" font ',10'
plot 'ey-point-1-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-1-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)'
set title "point 2:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6521 [0.6381, 0.6723]" font ',10'
plot 'ey-point-2-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-2-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)'
set title "point 5:  L 40, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.3053 [0.2966, 0.3136]" font ',10'
plot 'ey-point-5-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (1)', \
     'ey-point-5-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)', \
     'ey-point-5-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (8)'
unset multiplot
