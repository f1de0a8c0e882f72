# Finite size: F_ex L against 1/L (h = 5, E_cb = 0.1875, s_cb = 0.03125, H = 10.5)
# Written by wetsweep report; redraw with: gnuplot finite-size-2.gp
set terminal pngcairo size 900,600 enhanced font 'Sans,12' linewidth 1.2
set output 'finite-size-2.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Finite size: F_{ex} L against 1/L   (h = 5, E_{cb} = 0.1875, s_{cb} = 0.03125, H = 10.5)"
set xlabel '1/L  [1/d]     (top axis: L  [d])'
set ylabel 'F_{ex} L  [m g d]'
set xtics nomirror
set x2tics ("20" 0.05, "60" 0.01666666667)
set key top left Left reverse box opaque samplen 2
set xrange [0:0.055]
set x2range [0:0.055]
set yrange [7.434537924:10.96718158]   # room at the top for the key
set samples 200
plot 'finite-size-2-band.dat' using 1:2 with lines lw 2 lc rgb '#D62728' title "chosen: F_{ex} L = c0 + c1 / L, c_0 = 7.6255", \
     'finite-size-2.dat' using 2:3:4:5 with yerrorbars pt 7 ps 1.4 lw 1.5 lc rgb '#1F77B4' title 'measured F_{ex} L, 95% interval'
