# Section L (h = 5, E_cb = 0.1875, s_cb = 0.03125, H = 7.5)
# Written by wetsweep report; redraw with: gnuplot section-L-1.gp
set terminal pngcairo size 900,600 enhanced font 'Sans,12' linewidth 1.2
set output 'section-L-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Section (a): F_{ex} L against L   (h = 5, E_{cb} = 0.1875, s_{cb} = 0.03125, H = 7.5)"
set xlabel "L  [d]"
set ylabel "F_{ex} L  [m g d]"
set key top left Left reverse box opaque samplen 2
set xrange [16.8:63.2]
set yrange [8.47026242:10.09887693]   # room at the top for the key
set samples 200
intercept = 9.767247984
slope = -0.01728581901
f(x) = intercept + slope * x
mean = 9.015226496
plot 'section-L-1.dat' using 2:3:4:5 with yerrorbars pt 7 ps 1.4 lw 1.5 lc rgb '#1F77B4' title 'measured F_{ex} L, 95% interval', \
     f(x) with lines lw 2 lc rgb '#D62728' title "fit: F_{ex} L = 9.767 - 0.01729 L  (exact: no degree of freedom)", \
     mean with lines dt 2 lw 1.5 lc rgb '#555555' title "weighted mean 9.015"
