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
set title "point 13:  L 10, h 5, E_{cb} 0.1, s_{cb} 0.0625\nF_{ex} = 0.6075 [0.5899, 0.6241]" font ',10'
plot 'ey-point-13-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-13-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)', \
     'ey-point-13-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 14:  L 10, h 5, E_{cb} 0.225, s_{cb} 0.0625\nF_{ex} = 0.916 [0.897, 0.940]" font ',10'
plot 'ey-point-14-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-14-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)'
set title "point 15:  L 10, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.254 [1.225, 1.285]" font ',10'
plot 'ey-point-15-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-15-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)'
set title "point 16:  L 10, h 5, E_{cb} 0.5, s_{cb} 0.0625\nF_{ex} = 1.528 [1.485, 1.563]" font ',10'
plot 'ey-point-16-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-16-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
set title "point 17:  L 10, h 5, E_{cb} 0.6, s_{cb} 0.0625\nF_{ex} = 1.745 [1.707, 1.787]" font ',10'
plot 'ey-point-17-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-17-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)'
unset multiplot
