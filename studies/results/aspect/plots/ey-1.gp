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
set title "point 1:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.5997 [0.5917, 0.6091]" font ',10'
plot 'ey-point-1-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (11)', \
     'ey-point-1-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (15)'
set title "point 2:  L 30, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.3944 [0.3897, 0.4005]" font ',10'
plot 'ey-point-2-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-2-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (14)'
set title "point 3:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6449 [0.6352, 0.6538]" font ',10'
plot 'ey-point-3-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (13)', \
     'ey-point-3-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (15)'
set title "point 4:  L 30, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.4177 [0.4131, 0.4223]" font ',10'
plot 'ey-point-4-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-4-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (17)', \
     'ey-point-4-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (3)'
unset multiplot
