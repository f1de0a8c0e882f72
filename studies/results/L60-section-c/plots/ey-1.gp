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
set title "point 13:  L 60, h 5, E_{cb} 0.1, s_{cb} 0.0625\nF_{ex} = 0.0908 [0.0878, 0.0950]" font ',10'
plot 'ey-point-13-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (7)', \
     'ey-point-13-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (26)', \
     'ey-point-13-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (8)'
set title "point 14:  L 60, h 5, E_{cb} 0.225, s_{cb} 0.0625\nF_{ex} = 0.1401 [0.1317, 0.1586]" font ',10'
plot 'ey-point-14-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (1)', \
     'ey-point-14-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)', \
     'ey-point-14-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (3)'
set title "point 15:  L 60, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1977 [0.1949, 0.2008]" font ',10'
plot 'ey-point-15-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (15)', \
     'ey-point-15-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (11)'
set title "point 18:  L 60, h 5, E_{cb} 0.225, s_{cb} 0.0625\nF_{ex} = 0.1303 [0.1270, 0.1337]" font ',10'
plot 'ey-point-18-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (1)', \
     'ey-point-18-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-18-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (3)'
unset multiplot
