# Finite size: F_ex L against 1/L (h = 5, E_cb = 0.375, s_cb = 0.0625, H = 7.5)
# Written by wetsweep report; redraw with: gnuplot finite-size-1.gp
set terminal pngcairo size 900,600 enhanced font 'Sans,12' linewidth 1.2
set output 'finite-size-1.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title "Finite size: F_{ex} L against 1/L   (h = 5, E_{cb} = 0.375, s_{cb} = 0.0625, H = 7.5)"
set xlabel '1/L  [1/d]     (top axis: L  [d])'
set ylabel 'F_{ex} L  [m g d]'
set xtics nomirror
set x2tics ("10" 0.1, "20" 0.05, "30" 0.03333333333, "40" 0.025, "50" 0.02, "60" 0.01666666667)
set key top left Left reverse box opaque samplen 2
set xrange [0:0.11]
set x2range [0:0.11]
set yrange [10.2912995:14.49964157]   # room at the top for the key
set samples 200
g(x) = 11.79791384 + 12.30769391 * x
plot 'finite-size-1-band.dat' using 1:3:4 with filledcurves lc rgb '#B0D62728' title '95% band of the fit', \
     'finite-size-1-band.dat' using 1:2 with lines lw 2 lc rgb '#D62728' title "chosen: F_{ex} L = c0 + c1 / L + c2 / L^2, c_0 = 10.85 ± 0.17", \
     g(x) with lines dt 2 lw 1.5 lc rgb '#555555' title "not chosen: F_{ex} L = c0 + c1 / L", \
     'finite-size-1.dat' using 2:3:4:5 with yerrorbars pt 7 ps 1.4 lw 1.5 lc rgb '#1F77B4' title 'measured F_{ex} L, 95% interval'
