# Section E_cb (L = 60, h = 5, s_cb = 0.0625, H = 7.5)
# Written by wetsweep report; redraw with: gnuplot section-E_cb-1.gp
set terminal pngcairo size 900,600 enhanced font 'Sans,12' linewidth 1.2
set output 'section-E_cb-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Section (c): F_{ex} L against E_{cb}   (L = 60, h = 5, s_{cb} = 0.0625, H = 7.5)"
set xlabel "E_{cb}  [m g d]"
set ylabel "F_{ex} L  [m g d]"
set key top left Left reverse box opaque samplen 2
set xrange [0.06:0.64]
set yrange [3.330761883:22.84882626]   # room at the top for the key
set samples 200
intercept = 3.010716458
slope = 23.53275185
f(x) = intercept + slope * x
plot 'section-E_cb-1.dat' using 2:3:4:5 with yerrorbars pt 7 ps 1.4 lw 1.5 lc rgb '#1F77B4' title 'measured F_{ex} L, 95% interval', \
     f(x) with lines lw 2 lc rgb '#D62728' title "fit: F_{ex} L = 3.011 + 23.53 E_{cb}"
