# Measured C_f against L
# Written by wetsweep report; redraw with: gnuplot C_f-L.gp
set terminal pngcairo size 900,600 enhanced font 'Sans,12' linewidth 1.2
set output 'C_f-L.png'
set encoding utf8
set datafile missing '?'
set grid lc rgb '#D0D0D0'
set border lw 1
set title 'Measured flow-profile shape C_{f} against L (every fitted point)'
set xlabel 'L  [d]'
set ylabel 'C_{f}'
set key top right Left reverse box opaque samplen 2
set xrange [16.8:63.2]
set yrange [0.4911797402:0.6146633768]   # room at the top for the key
plot 'C_f-L.dat' using 2:3 with points pt 7 ps 1.4 lc rgb '#1F77B4' title 'measured C_{f}', \
     0.5 with lines dt 2 lw 1.5 lc rgb '#555555' title "stated C_{f} = 0.5 (cosine profile)"
