# E_y(t) / N of the runs, by point
# Written by wetsweep report; redraw with: gnuplot ey-2.gp
set terminal pngcairo size 1680,1330 enhanced font 'Sans,10' linewidth 1.2
set output 'ey-2.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set multiplot layout 3,3 title "E_y(t) / N of every run  (page 2 of 5)" font ',12'
set logscale y
set format y '10^{%L}'
set xlabel 't  [(d/g)^{1/2}]'
set ylabel 'E_y / N  [m g d]'
set key top right Left reverse box opaque samplen 1.5 font ',9'
set title "point 69:  L 25, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.5130 [0.5036, 0.5246]" font ',10'
plot 'ey-point-69-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-69-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (8)', \
     'ey-point-69-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 4:  L 20, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.5435 [0.5271, 0.5566]" font ',10'
plot 'ey-point-4-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-4-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (9)', \
     'ey-point-4-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 5:  L 20, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6039 [0.5867, 0.6210]" font ',10'
plot 'ey-point-5-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (7)', \
     'ey-point-5-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)', \
     'ey-point-5-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 7:  L 20, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.5463 [0.5322, 0.5617]" font ',10'
plot 'ey-point-7-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-7-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
set title "point 8:  L 20, h 4, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6036 [0.5898, 0.6181]" font ',10'
plot 'ey-point-8-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-8-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (11)', \
     'ey-point-8-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 9:  L 20, h 5, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6516 [0.6387, 0.6658]" font ',10'
plot 'ey-point-9-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (10)', \
     'ey-point-9-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)', \
     'ey-point-9-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (1)'
set title "point 10:  L 20, h 6, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.692 [0.670, 0.712]" font ',10'
plot 'ey-point-10-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (12)', \
     'ey-point-10-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (16)', \
     'ey-point-10-undecided.dat' using 1:2 with lines lw 1.2 lc rgb '#607F7F7F' title 'undecided (2)'
set title "point 11:  L 20, h 7, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.6743 [0.6563, 0.6959]" font ',10'
plot 'ey-point-11-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (9)', \
     'ey-point-11-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (7)'
set title "point 12:  L 20, h 3, E_{cb} 0.375, s_{cb} 0.0625\nF_{ex} = 0.5636 [0.5487, 0.5800]" font ',10'
plot 'ey-point-12-flowing.dat' using 1:2 with lines lw 1.2 lc rgb '#501F77B4' title 'flowing (8)', \
     'ey-point-12-arrested.dat' using 1:2 with lines lw 1.2 lc rgb '#50D62728' title 'arrested (10)'
unset multiplot
