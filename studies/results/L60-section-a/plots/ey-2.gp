# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-2.gp
set terminal pngcairo size 1120,900 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-2.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 2,2 title "E_y(t) / N of every run  (page 2 of 2)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 10:  L 40, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.3043 [0.2974, 0.3121]" font ',10'
plot 'ey-point-10-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (2)', \
     'ey-point-10-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-10-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (6)'
set title "point 11:  L 50, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.2360 [0.2310, 0.2408]" font ',10'
plot 'ey-point-11-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)', \
     'ey-point-11-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (9)'
set title "point 12:  L 60, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1977 [0.1939, 0.2035]" font ',10'
plot 'ey-point-12-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)', \
     'ey-point-12-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (5)'
unset multiplot
