# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-3.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-3.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run  (page 3 of 5)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 13:  L 20, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6075 [0.5876, 0.6240]" font ',10'
plot 'ey-point-13-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-13-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 15:  L 20, h 6, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6854 [0.6677, 0.7046]" font ',10'
plot 'ey-point-15-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (17)', \
     'ey-point-15-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (14)', \
     'ey-point-15-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 25:  L 20, h 5, E_{cb} 0.1, s_{cb} 0.0625\nF_{ex} = 0.2468 [0.2407, 0.2518]" font ',10'
plot 'ey-point-25-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (14)', \
     'ey-point-25-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-25-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 26:  L 20, h 5, E_{cb} 0.225, s_{cb} 0.0625\nF_{ex} = 0.4381 [0.4259, 0.4512]" font ',10'
plot 'ey-point-26-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (18)', \
     'ey-point-26-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (18)', \
     'ey-point-26-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (4)'
set title "point 28:  L 20, h 5, E_{cb} 0.5, s_{cb} 0.0625\nF_{ex} = 0.798 [0.777, 0.820]" font ',10'
plot 'ey-point-28-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-28-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
set title "point 29:  L 20, h 5, E_{cb} 0.6, s_{cb} 0.0625\nF_{ex} = 0.906 [0.882, 0.930]" font ',10'
plot 'ey-point-29-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-29-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)'
set title "point 30:  L 20, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.4867 [0.4715, 0.5005]" font ',10'
plot 'ey-point-30-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-30-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-30-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 31:  L 20, h 5, E_{cb} 0.28125, s_{cb} 0.046875\nF_{ex} = 0.5712 [0.5579, 0.5902]" font ',10'
plot 'ey-point-31-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-31-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)', \
     'ey-point-31-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 33:  L 20, h 5, E_{cb} 0.5625, s_{cb} 0.09375\nF_{ex} = 0.791 [0.772, 0.813]" font ',10'
plot 'ey-point-33-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-33-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
unset multiplot
