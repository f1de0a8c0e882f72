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
set title "point 11:  L 50, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.2360 [0.2310, 0.2408]" font ',10'
plot 'ey-point-11-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)', \
     'ey-point-11-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (9)'
set title "point 12:  L 60, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1977 [0.1939, 0.2035]" font ',10'
plot 'ey-point-12-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)', \
     'ey-point-12-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (5)'
set title "point 13:  L 60, h 5, E_{cb} 0.1, s_{cb} 0.0625\nF_{ex} = 0.0904 [0.0881, 0.0930]" font ',10'
plot 'ey-point-13-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-13-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (30)', \
     'ey-point-13-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (8)'
set title "point 14:  L 60, h 5, E_{cb} 0.225, s_{cb} 0.0625\nF_{ex} = 0.1348 [0.1313, 0.1386]" font ',10'
plot 'ey-point-14-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (1)', \
     'ey-point-14-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-14-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (7)'
set title "point 15:  L 60, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.1977 [0.1949, 0.2008]" font ',10'
plot 'ey-point-15-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (15)', \
     'ey-point-15-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (11)'
set title "point 16:  L 60, h 5, E_{cb} 0.5, s_{cb} 0.0625\nF_{ex} = 0.2479 [0.2423, 0.2572]" font ',10'
plot 'ey-point-16-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)', \
     'ey-point-16-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (4)'
set title "point 17:  L 60, h 5, E_{cb} 0.6, s_{cb} 0.0625\nF_{ex} = 0.2858 [0.2794, 0.2965]" font ',10'
plot 'ey-point-17-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)', \
     'ey-point-17-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (4)'
set title "point 18:  L 60, h 5, E_{cb} 0.225, s_{cb} 0.0625\nF_{ex} = 0.1354 [0.1316, 0.1395]" font ',10'
plot 'ey-point-18-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-18-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (17)', \
     'ey-point-18-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (5)'
set title "point 19:  L 60, h 5, E_{cb} 0.1875, s_{cb} 0.03125\nF_{ex} = 0.1455 [0.1427, 0.1498]" font ',10'
plot 'ey-point-19-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (5)', \
     'ey-point-19-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-19-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (3)'
unset multiplot
