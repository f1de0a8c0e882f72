# Section h (L = 60, E_cb = 0.375, s_cb = 0.0625, H = 10.5)
# Written by wetsweep report; redraw with: gnuplot section-h-2.gp
set terminal pngcairo size 900,600 enhanced font 'Sans,12' linewidth 1.2
set output 'section-h-2.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Section (b): F_{ex} L against h   (L = 60, E_{cb} = 0.375, s_{cb} = 0.0625, H = 10.5)"
set xlabel "h  [d]"
set ylabel "F_{ex} L  [m g d]"
set key top left Left reverse box opaque samplen 2
set xrange [2.92:4.08]
set yrange [9.514751308:11.96693626]   # room at the top for the key
set samples 200
intercept = 6.438801981
slope = 1.154256199
f(x) = intercept + slope * x
plot 'section-h-2.dat' using 2:3:4:5 with yerrorbars pt 7 ps 1.4 lw 1.5 lc rgb '#1F77B4' title 'measured F_{ex} L, 95% interval', \
     f(x) with lines lw 2 lc rgb '#D62728' title "fit: F_{ex} L = 6.439 + 1.154 h  (exact: no degree of freedom)"
