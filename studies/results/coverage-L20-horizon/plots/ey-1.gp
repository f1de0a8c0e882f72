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
set title "point 1:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6480 [0.6327, 0.6689]" font ',10'
plot 'ey-point-1-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-1-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)'
set title "point 2:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6456 [0.6269, 0.6633]" font ',10'
plot 'ey-point-2-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (14)', \
     'ey-point-2-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)'
set title "point 3:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6451 [0.6323, 0.6629]" font ',10'
plot 'ey-point-3-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-3-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
set title "point 4:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6480 [0.6331, 0.6665]" font ',10'
plot 'ey-point-4-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-4-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)'
set title "point 5:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6490 [0.6338, 0.6702]" font ',10'
plot 'ey-point-5-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-5-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)'
set title "point 6:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6473 [0.6308, 0.6635]" font ',10'
plot 'ey-point-6-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (11)', \
     'ey-point-6-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)'
set title "point 7:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6459 [0.6267, 0.6641]" font ',10'
plot 'ey-point-7-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-7-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (6)'
set title "point 8:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6490 [0.6338, 0.6702]" font ',10'
plot 'ey-point-8-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-8-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)'
set title "point 9:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6463 [0.6292, 0.6672]" font ',10'
plot 'ey-point-9-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (13)', \
     'ey-point-9-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (13)'
unset multiplot
