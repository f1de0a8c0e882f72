# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-2.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-2.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run  (page 2 of 4)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 7:  L 20, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.5463 [0.5322, 0.5617]" font ',10'
plot 'ey-point-7-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-7-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 8:  L 20, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6036 [0.5898, 0.6181]" font ',10'
plot 'ey-point-8-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-8-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)', \
     'ey-point-8-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 9:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.652 [0.616, 0.694]" font ',10'
plot 'ey-point-9-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (7)', \
     'ey-point-9-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (4)', \
     'ey-point-9-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 12:  L 20, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.5636 [0.5487, 0.5800]" font ',10'
plot 'ey-point-12-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-12-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 13:  L 20, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.612 [0.591, 0.638]" font ',10'
plot 'ey-point-13-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (6)', \
     'ey-point-13-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 25:  L 20, h 5, E_{cb} 0.1, s_{cb} 0.0625\nF_{ex} = 0.2558 [0.2422, 0.2757]" font ',10'
plot 'ey-point-25-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (6)', \
     'ey-point-25-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)', \
     'ey-point-25-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (3)'
set title "point 30:  L 20, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.488 [0.465, 0.512]" font ',10'
plot 'ey-point-30-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (7)', \
     'ey-point-30-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)', \
     'ey-point-30-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 35:  L 50, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.25 [0.00, 0.50]" font ',10'
plot 'ey-point-35-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (1)', \
     'ey-point-35-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 36:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6474 [0.6412, 0.6537]" font ',10'
plot 'ey-point-36-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (17)', \
     'ey-point-36-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-36-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (3)'
unset multiplot
