# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-1.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run  (page 1 of 4)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 1:  L 10, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.280 [1.251, 1.323]" font ',10'
plot 'ey-point-1-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (12)', \
     'ey-point-1-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 2:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6481 [0.6323, 0.6661]" font ',10'
plot 'ey-point-2-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-2-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)', \
     'ey-point-2-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 3:  L 30, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.4167 [0.4085, 0.4281]" font ',10'
plot 'ey-point-3-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (7)', \
     'ey-point-3-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (15)', \
     'ey-point-3-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (4)'
set title "point 4:  L 40, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.3043 [0.2964, 0.3111]" font ',10'
plot 'ey-point-4-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-4-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (23)', \
     'ey-point-4-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (7)'
set title "point 5:  L 50, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.2386 [0.2341, 0.2442]" font ',10'
plot 'ey-point-5-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (2)', \
     'ey-point-5-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (15)', \
     'ey-point-5-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (9)'
set title "point 7:  L 10, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 1.275 [1.249, 1.312]" font ',10'
plot 'ey-point-7-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (5)', \
     'ey-point-7-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (13)'
set title "point 8:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6458 [0.6293, 0.6675]" font ',10'
plot 'ey-point-8-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (12)', \
     'ey-point-8-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 9:  L 30, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.4216 [0.4101, 0.4341]" font ',10'
plot 'ey-point-9-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (3)', \
     'ey-point-9-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (5)', \
     'ey-point-9-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 10:  L 40, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.3043 [0.2974, 0.3121]" font ',10'
plot 'ey-point-10-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (2)', \
     'ey-point-10-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (12)', \
     'ey-point-10-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (6)'
unset multiplot
