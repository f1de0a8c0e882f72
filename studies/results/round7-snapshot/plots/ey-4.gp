# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-4.gp
set terminal pngcairo size 1120,900 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-4.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 2,2 title "E_y(t) / N of every run  (page 4 of 4)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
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
