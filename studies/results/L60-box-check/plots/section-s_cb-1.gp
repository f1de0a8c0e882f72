# Section s_cb (L = 60, h = 5, E_cb/s_cb = 6, H = 7.5)
# Written by wetsweep report; redraw with: gnuplot section-s_cb-1.gp
set terminal pngcairo size 900,600 enhanced font 'Sans,12' linewidth 1.2
set output 'section-s_cb-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Section (d): F_{ex} L against s_{cb}   (L = 60, h = 5, E_{cb}/s_{cb} = 6, H = 7.5)"
set xlabel "s_{cb}  [d]   (E_{cb} = R s_{cb})"
set ylabel "F_{ex} L  [m g d]"
set key top left Left reverse box opaque samplen 2
set xrange [0.02375:0.1325]
set yrange [7.428331458:21.41643376]   # room at the top for the key
set samples 200
intercept = 6.074607868
slope = 89.94841126
f(x) = intercept + slope * x
plot 'section-s_cb-1.dat' using 2:3:4:5 with yerrorbars pt 7 ps 1.4 lw 1.5 lc rgb '#1F77B4' title 'measured F_{ex} L, 95% interval', \
     f(x) with lines lw 2 lc rgb '#D62728' title "fit: F_{ex} L = 6.075 + 89.95 s_{cb}"
