# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-1.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run  (page 1 of 5)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 17:  L 10, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.264 [1.237, 1.303]" font ',10'
plot 'ey-point-17-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-17-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)', \
     'ey-point-17-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 18:  L 15, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.821 [0.799, 0.845]" font ',10'
plot 'ey-point-18-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (7)', \
     'ey-point-18-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)'
set title "point 20:  L 30, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.4207 [0.4114, 0.4310]" font ',10'
plot 'ey-point-20-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-20-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)', \
     'ey-point-20-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 21:  L 40, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.3102 [0.3029, 0.3177]" font ',10'
plot 'ey-point-21-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (15)', \
     'ey-point-21-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)', \
     'ey-point-21-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (4)'
set title "point 22:  L 10, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.262 [1.233, 1.302]" font ',10'
plot 'ey-point-22-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (11)', \
     'ey-point-22-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)'
set title "point 23:  L 15, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.8327 [0.8128, 0.8518]" font ',10'
plot 'ey-point-23-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-23-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)', \
     'ey-point-23-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 24:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6521 [0.6353, 0.6708]" font ',10'
plot 'ey-point-24-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-24-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)', \
     'ey-point-24-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 67:  L 18, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.701 [0.680, 0.722]" font ',10'
plot 'ey-point-67-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (13)', \
     'ey-point-67-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (17)'
set title "point 68:  L 22, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.5881 [0.5757, 0.6025]" font ',10'
plot 'ey-point-68-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-68-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)', \
     'ey-point-68-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
unset multiplot
