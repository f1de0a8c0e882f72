# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-1.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run  (page 1 of 2)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 23:  L 15, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.8153 [0.7976, 0.8313]" font ',10'
plot 'ey-point-23-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-23-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-23-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 24:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6550 [0.6408, 0.6720]" font ',10'
plot 'ey-point-24-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-24-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)', \
     'ey-point-24-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (6)'
set title "point 25:  L 10, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.126 [1.094, 1.152]" font ',10'
plot 'ey-point-25-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-25-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 26:  L 10, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.188 [1.155, 1.216]" font ',10'
plot 'ey-point-26-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-26-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 27:  L 10, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.254 [1.225, 1.285]" font ',10'
plot 'ey-point-27-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-27-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)'
set title "point 28:  L 10, h 6, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.327 [1.292, 1.360]" font ',10'
plot 'ey-point-28-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (12)', \
     'ey-point-28-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)', \
     'ey-point-28-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 29:  L 10, h 7, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.418 [1.373, 1.455]" font ',10'
plot 'ey-point-29-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (11)', \
     'ey-point-29-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-29-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (5)'
set title "point 30:  L 10, h 5, E_{cb} 0.1, s_{cb} 0.0625\nF_{ex} = 0.6075 [0.5899, 0.6241]" font ',10'
plot 'ey-point-30-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-30-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)', \
     'ey-point-30-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 31:  L 10, h 5, E_{cb} 0.225, s_{cb} 0.0625\nF_{ex} = 0.916 [0.897, 0.940]" font ',10'
plot 'ey-point-31-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-31-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)'
unset multiplot
