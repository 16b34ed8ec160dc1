# cradle plot: the figures' gnuplot script; `gnuplot figures.gp` in this
# directory redraws them from the .dat files beside it.
set encoding utf8

set terminal pngcairo size 1200,900 font "DejaVu Sans,10"
set output "links.png"
set grid
set border lw 1
set style textbox opaque noborder
set multiplot title "Roll, link length and slip"
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.662963
set tmargin at screen 0.897778
set title "roll r_a Δθ, link 1"
set ylabel "m"
set yrange [-0.0391114:0.00506441]
plot "estimate0.dat" using 1:($2-2*$16):($2+2*$16) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($2-2*$16):($2+2*$16) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:2 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:2 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:2 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.662963
set tmargin at screen 0.897778
set title "roll r_a Δθ, link 2"
set ylabel "m"
set yrange [-0.0063368:0.0712508]
plot "estimate0.dat" using 1:($3-2*$17):($3+2*$17) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($3-2*$17):($3+2*$17) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:3 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:3 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:3 with lines lw 1.5 lc rgb "#1f77b4" notitle
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.359259
set tmargin at screen 0.594074
set title "length l, link 1"
set ylabel "m"
set yrange [0.0454067:0.404407]
plot "estimate0.dat" using 1:($4-2*$18):($4+2*$18) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($4-2*$18):($4+2*$18) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:4 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:4 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:4 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.359259
set tmargin at screen 0.594074
set title "length l, link 2"
set ylabel "m"
set yrange [0.178267:0.495807]
plot "estimate0.dat" using 1:($5-2*$19):($5+2*$19) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($5-2*$19):($5+2*$19) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:5 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:5 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:5 with lines lw 1.5 lc rgb "#1f77b4" notitle
set xlabel "t (s)"
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.0555556
set tmargin at screen 0.29037
set title "slip d, link 1"
set ylabel "m"
set yrange [-0.290791:0.0473279]
plot "estimate0.dat" using 1:($6-2*$20):($6+2*$20) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($6-2*$20):($6+2*$20) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:6 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:6 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:6 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.0555556
set tmargin at screen 0.29037
set title "slip d, link 2"
set ylabel "m"
set yrange [-0.146255:0.103686]
plot "estimate0.dat" using 1:($7-2*$21):($7+2*$21) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($7-2*$21):($7+2*$21) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:7 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:7 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:7 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.02
set rmargin at screen 0.98
set bmargin at screen 0.935556
set tmargin at screen 0.957778
unset title
unset xlabel
unset ylabel
unset border
unset tics
unset grid
set xrange [0:1]
set yrange [0:1]
set key at screen 0.5,0.946667 center center horizontal noenhanced samplen 3
plot NaN with lines lw 2.5 lc rgb "#000000" title "truth", NaN with lines lw 1.5 lc rgb "#1f77b4" title "batch (±2σ)", NaN with lines lw 1.5 lc rgb "#d62728" title "online (±2σ)"
unset multiplot
unset output
reset

set terminal svg size 1200,900 font "DejaVu Sans,10" dynamic
set output "links.svg"
set grid
set border lw 1
set style textbox opaque noborder
set multiplot title "Roll, link length and slip"
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.662963
set tmargin at screen 0.897778
set title "roll r_a Δθ, link 1"
set ylabel "m"
set yrange [-0.0391114:0.00506441]
plot "estimate0.dat" using 1:($2-2*$16):($2+2*$16) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($2-2*$16):($2+2*$16) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:2 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:2 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:2 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.662963
set tmargin at screen 0.897778
set title "roll r_a Δθ, link 2"
set ylabel "m"
set yrange [-0.0063368:0.0712508]
plot "estimate0.dat" using 1:($3-2*$17):($3+2*$17) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($3-2*$17):($3+2*$17) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:3 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:3 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:3 with lines lw 1.5 lc rgb "#1f77b4" notitle
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.359259
set tmargin at screen 0.594074
set title "length l, link 1"
set ylabel "m"
set yrange [0.0454067:0.404407]
plot "estimate0.dat" using 1:($4-2*$18):($4+2*$18) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($4-2*$18):($4+2*$18) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:4 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:4 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:4 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.359259
set tmargin at screen 0.594074
set title "length l, link 2"
set ylabel "m"
set yrange [0.178267:0.495807]
plot "estimate0.dat" using 1:($5-2*$19):($5+2*$19) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($5-2*$19):($5+2*$19) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:5 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:5 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:5 with lines lw 1.5 lc rgb "#1f77b4" notitle
set xlabel "t (s)"
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.0555556
set tmargin at screen 0.29037
set title "slip d, link 1"
set ylabel "m"
set yrange [-0.290791:0.0473279]
plot "estimate0.dat" using 1:($6-2*$20):($6+2*$20) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($6-2*$20):($6+2*$20) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:6 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:6 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:6 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.0555556
set tmargin at screen 0.29037
set title "slip d, link 2"
set ylabel "m"
set yrange [-0.146255:0.103686]
plot "estimate0.dat" using 1:($7-2*$21):($7+2*$21) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($7-2*$21):($7+2*$21) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:7 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:7 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:7 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.02
set rmargin at screen 0.98
set bmargin at screen 0.935556
set tmargin at screen 0.957778
unset title
unset xlabel
unset ylabel
unset border
unset tics
unset grid
set xrange [0:1]
set yrange [0:1]
set key at screen 0.5,0.946667 center center horizontal noenhanced samplen 3
plot NaN with lines lw 2.5 lc rgb "#000000" title "truth", NaN with lines lw 1.5 lc rgb "#1f77b4" title "batch (±2σ)", NaN with lines lw 1.5 lc rgb "#d62728" title "online (±2σ)"
unset multiplot
unset output
reset

set terminal pngcairo size 1200,900 font "DejaVu Sans,10"
set output "velocities.png"
set grid
set border lw 1
set style textbox opaque noborder
set multiplot title "Roll, link and slip velocities"
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.662963
set tmargin at screen 0.897778
set title "roll velocity r_a dθ/dt, link 1"
set ylabel "m/s"
set yrange [-0.11953:0.0834442]
plot "estimate0.dat" using 1:($8-2*$22):($8+2*$22) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($8-2*$22):($8+2*$22) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:8 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:8 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:8 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.662963
set tmargin at screen 0.897778
set title "roll velocity r_a dθ/dt, link 2"
set ylabel "m/s"
set yrange [-0.085349:0.116152]
plot "estimate0.dat" using 1:($9-2*$23):($9+2*$23) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($9-2*$23):($9+2*$23) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:9 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:9 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:9 with lines lw 1.5 lc rgb "#1f77b4" notitle
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.359259
set tmargin at screen 0.594074
set title "link velocity dl/dt, link 1"
set ylabel "m/s"
set yrange [-0.504314:0.38364]
plot "estimate0.dat" using 1:($10-2*$24):($10+2*$24) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($10-2*$24):($10+2*$24) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:10 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:10 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:10 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.359259
set tmargin at screen 0.594074
set title "link velocity dl/dt, link 2"
set ylabel "m/s"
set yrange [-0.411925:0.473768]
plot "estimate0.dat" using 1:($11-2*$25):($11+2*$25) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($11-2*$25):($11+2*$25) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:11 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:11 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:11 with lines lw 1.5 lc rgb "#1f77b4" notitle
set xlabel "t (s)"
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.0555556
set tmargin at screen 0.29037
set title "slip velocity dd/dt, link 1"
set ylabel "m/s"
set yrange [-0.484812:0.352633]
plot "estimate0.dat" using 1:($12-2*$26):($12+2*$26) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($12-2*$26):($12+2*$26) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:12 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:12 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:12 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.0555556
set tmargin at screen 0.29037
set title "slip velocity dd/dt, link 2"
set ylabel "m/s"
set yrange [-0.38346:0.412176]
plot "estimate0.dat" using 1:($13-2*$27):($13+2*$27) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($13-2*$27):($13+2*$27) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:13 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:13 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:13 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.02
set rmargin at screen 0.98
set bmargin at screen 0.935556
set tmargin at screen 0.957778
unset title
unset xlabel
unset ylabel
unset border
unset tics
unset grid
set xrange [0:1]
set yrange [0:1]
set key at screen 0.5,0.946667 center center horizontal noenhanced samplen 3
plot NaN with lines lw 2.5 lc rgb "#000000" title "truth", NaN with lines lw 1.5 lc rgb "#1f77b4" title "batch (±2σ)", NaN with lines lw 1.5 lc rgb "#d62728" title "online (±2σ)"
unset multiplot
unset output
reset

set terminal svg size 1200,900 font "DejaVu Sans,10" dynamic
set output "velocities.svg"
set grid
set border lw 1
set style textbox opaque noborder
set multiplot title "Roll, link and slip velocities"
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.662963
set tmargin at screen 0.897778
set title "roll velocity r_a dθ/dt, link 1"
set ylabel "m/s"
set yrange [-0.11953:0.0834442]
plot "estimate0.dat" using 1:($8-2*$22):($8+2*$22) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($8-2*$22):($8+2*$22) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:8 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:8 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:8 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.662963
set tmargin at screen 0.897778
set title "roll velocity r_a dθ/dt, link 2"
set ylabel "m/s"
set yrange [-0.085349:0.116152]
plot "estimate0.dat" using 1:($9-2*$23):($9+2*$23) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($9-2*$23):($9+2*$23) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:9 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:9 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:9 with lines lw 1.5 lc rgb "#1f77b4" notitle
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.359259
set tmargin at screen 0.594074
set title "link velocity dl/dt, link 1"
set ylabel "m/s"
set yrange [-0.504314:0.38364]
plot "estimate0.dat" using 1:($10-2*$24):($10+2*$24) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($10-2*$24):($10+2*$24) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:10 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:10 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:10 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.359259
set tmargin at screen 0.594074
set title "link velocity dl/dt, link 2"
set ylabel "m/s"
set yrange [-0.411925:0.473768]
plot "estimate0.dat" using 1:($11-2*$25):($11+2*$25) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($11-2*$25):($11+2*$25) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:11 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:11 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:11 with lines lw 1.5 lc rgb "#1f77b4" notitle
set xlabel "t (s)"
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.0555556
set tmargin at screen 0.29037
set title "slip velocity dd/dt, link 1"
set ylabel "m/s"
set yrange [-0.484812:0.352633]
plot "estimate0.dat" using 1:($12-2*$26):($12+2*$26) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($12-2*$26):($12+2*$26) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:12 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:12 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:12 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.0555556
set tmargin at screen 0.29037
set title "slip velocity dd/dt, link 2"
set ylabel "m/s"
set yrange [-0.38346:0.412176]
plot "estimate0.dat" using 1:($13-2*$27):($13+2*$27) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($13-2*$27):($13+2*$27) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     "truth.dat" using 1:13 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 1:13 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:13 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.02
set rmargin at screen 0.98
set bmargin at screen 0.935556
set tmargin at screen 0.957778
unset title
unset xlabel
unset ylabel
unset border
unset tics
unset grid
set xrange [0:1]
set yrange [0:1]
set key at screen 0.5,0.946667 center center horizontal noenhanced samplen 3
plot NaN with lines lw 2.5 lc rgb "#000000" title "truth", NaN with lines lw 1.5 lc rgb "#1f77b4" title "batch (±2σ)", NaN with lines lw 1.5 lc rgb "#d62728" title "online (±2σ)"
unset multiplot
unset output
reset

set terminal pngcairo size 1200,1016 font "DejaVu Sans,10"
set output "joint_path.png"
set grid
set border lw 1
set style textbox opaque noborder
set title "Path of joint 3"
set xlabel "p3x (m)"
set ylabel "p3y (m)"
set size ratio -1
set xrange [-0.401732:-0.103671]
set yrange [-0.179135:0.0542332]
set key outside below center horizontal noenhanced
plot "truth.dat" using 14:15 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 14:15 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 14:15 with lines lw 1.5 lc rgb "#1f77b4" notitle, \
     "time_marks.dat" using 1:2:3 with labels point pt 7 ps 1.2 lc rgb "#000000" offset char 0.7,0.7 left boxed font ",9" notitle, \
     NaN with lines lw 2.5 lc rgb "#000000" title "truth", \
     NaN with lines lw 1.5 lc rgb "#1f77b4" title "batch", \
     NaN with lines lw 1.5 lc rgb "#d62728" title "online"
set size noratio
unset output
reset

set terminal svg size 1200,1016 font "DejaVu Sans,10" dynamic
set output "joint_path.svg"
set grid
set border lw 1
set style textbox opaque noborder
set title "Path of joint 3"
set xlabel "p3x (m)"
set ylabel "p3y (m)"
set size ratio -1
set xrange [-0.401732:-0.103671]
set yrange [-0.179135:0.0542332]
set key outside below center horizontal noenhanced
plot "truth.dat" using 14:15 with lines lw 2.5 lc rgb "#000000" notitle, \
     "estimate1.dat" using 14:15 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 14:15 with lines lw 1.5 lc rgb "#1f77b4" notitle, \
     "time_marks.dat" using 1:2:3 with labels point pt 7 ps 1.2 lc rgb "#000000" offset char 0.7,0.7 left boxed font ",9" notitle, \
     NaN with lines lw 2.5 lc rgb "#000000" title "truth", \
     NaN with lines lw 1.5 lc rgb "#1f77b4" title "batch", \
     NaN with lines lw 1.5 lc rgb "#d62728" title "online"
set size noratio
unset output
reset

set terminal pngcairo size 1200,722 font "DejaVu Sans,10"
set output "snapshots.png"
set grid
set border lw 1
set style textbox opaque noborder
set title "Configurations (truth; batch dashed)" noenhanced
set xlabel "x (m)"
set ylabel "y (m)"
set size ratio -1
set xrange [-1.02772:0.579353]
set yrange [-0.204457:0.616714]
set key outside below center horizontal
set object 1 circle at 0,0 size 0.1 fs empty border lc rgb "#808080" lw 1.5 back
set object 2 circle at -0.6,0 size 0.1 fs empty border lc rgb "#808080" lw 1.5 back
plot "snapshots_reference.dat" index 0 with lines lw 2 lc rgb "#0072B2" title "t = 0.00 s", "snapshots_reference.dat" index 1 with points pt 7 ps 0.9 lc rgb "#0072B2" notitle, "snapshots_estimate.dat" index 0 with lines lw 1.2 dt 2 lc rgb "#0072B2" notitle, \
     "snapshots_reference.dat" index 2 with lines lw 2 lc rgb "#E69F00" title "t = 1.00 s", "snapshots_reference.dat" index 3 with points pt 7 ps 0.9 lc rgb "#E69F00" notitle, "snapshots_estimate.dat" index 2 with lines lw 1.2 dt 2 lc rgb "#E69F00" notitle, \
     "snapshots_reference.dat" index 4 with lines lw 2 lc rgb "#2ca02c" title "t = 2.00 s", "snapshots_reference.dat" index 5 with points pt 7 ps 0.9 lc rgb "#2ca02c" notitle, "snapshots_estimate.dat" index 4 with lines lw 1.2 dt 2 lc rgb "#2ca02c" notitle, \
     "snapshots_reference.dat" index 6 with lines lw 2 lc rgb "#CC79A7" title "t = 3.00 s", "snapshots_reference.dat" index 7 with points pt 7 ps 0.9 lc rgb "#CC79A7" notitle, "snapshots_estimate.dat" index 6 with lines lw 1.2 dt 2 lc rgb "#CC79A7" notitle, \
     "snapshots_reference.dat" index 8 with lines lw 2 lc rgb "#000000" title "t = 4.00 s", "snapshots_reference.dat" index 9 with points pt 7 ps 0.9 lc rgb "#000000" notitle, "snapshots_estimate.dat" index 8 with lines lw 1.2 dt 2 lc rgb "#000000" notitle, \
     "snapshots_reference.dat" index 10 with lines lw 2 lc rgb "#d62728" title "t = 5.00 s", "snapshots_reference.dat" index 11 with points pt 7 ps 0.9 lc rgb "#d62728" notitle, "snapshots_estimate.dat" index 10 with lines lw 1.2 dt 2 lc rgb "#d62728" notitle
unset object
set size noratio
unset output
reset

set terminal svg size 1200,722 font "DejaVu Sans,10" dynamic
set output "snapshots.svg"
set grid
set border lw 1
set style textbox opaque noborder
set title "Configurations (truth; batch dashed)" noenhanced
set xlabel "x (m)"
set ylabel "y (m)"
set size ratio -1
set xrange [-1.02772:0.579353]
set yrange [-0.204457:0.616714]
set key outside below center horizontal
set object 1 circle at 0,0 size 0.1 fs empty border lc rgb "#808080" lw 1.5 back
set object 2 circle at -0.6,0 size 0.1 fs empty border lc rgb "#808080" lw 1.5 back
plot "snapshots_reference.dat" index 0 with lines lw 2 lc rgb "#0072B2" title "t = 0.00 s", "snapshots_reference.dat" index 1 with points pt 7 ps 0.9 lc rgb "#0072B2" notitle, "snapshots_estimate.dat" index 0 with lines lw 1.2 dt 2 lc rgb "#0072B2" notitle, \
     "snapshots_reference.dat" index 2 with lines lw 2 lc rgb "#E69F00" title "t = 1.00 s", "snapshots_reference.dat" index 3 with points pt 7 ps 0.9 lc rgb "#E69F00" notitle, "snapshots_estimate.dat" index 2 with lines lw 1.2 dt 2 lc rgb "#E69F00" notitle, \
     "snapshots_reference.dat" index 4 with lines lw 2 lc rgb "#2ca02c" title "t = 2.00 s", "snapshots_reference.dat" index 5 with points pt 7 ps 0.9 lc rgb "#2ca02c" notitle, "snapshots_estimate.dat" index 4 with lines lw 1.2 dt 2 lc rgb "#2ca02c" notitle, \
     "snapshots_reference.dat" index 6 with lines lw 2 lc rgb "#CC79A7" title "t = 3.00 s", "snapshots_reference.dat" index 7 with points pt 7 ps 0.9 lc rgb "#CC79A7" notitle, "snapshots_estimate.dat" index 6 with lines lw 1.2 dt 2 lc rgb "#CC79A7" notitle, \
     "snapshots_reference.dat" index 8 with lines lw 2 lc rgb "#000000" title "t = 4.00 s", "snapshots_reference.dat" index 9 with points pt 7 ps 0.9 lc rgb "#000000" notitle, "snapshots_estimate.dat" index 8 with lines lw 1.2 dt 2 lc rgb "#000000" notitle, \
     "snapshots_reference.dat" index 10 with lines lw 2 lc rgb "#d62728" title "t = 5.00 s", "snapshots_reference.dat" index 11 with points pt 7 ps 0.9 lc rgb "#d62728" notitle, "snapshots_estimate.dat" index 10 with lines lw 1.2 dt 2 lc rgb "#d62728" notitle
unset object
set size noratio
unset output
reset

set terminal pngcairo size 1200,900 font "DejaVu Sans,10"
set output "errors.png"
set grid
set border lw 1
set style textbox opaque noborder
set multiplot title "Estimation errors against the truth"
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.738889
set tmargin at screen 0.897778
set title "error of l, link 1"
set ylabel "error (m)"
set yrange [-0.02393:0.02393]
plot "estimate0.dat" using 1:($32-2*$18):($32+2*$18) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($32-2*$18):($32+2*$18) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:32 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:32 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.738889
set tmargin at screen 0.897778
set title "error of l, link 2"
set ylabel "error (m)"
set yrange [-0.0213467:0.0213467]
plot "estimate0.dat" using 1:($33-2*$19):($33+2*$19) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($33-2*$19):($33+2*$19) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:33 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:33 with lines lw 1.5 lc rgb "#1f77b4" notitle
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.511111
set tmargin at screen 0.67
set title "error of dl/dt, link 1"
set ylabel "error (m/s)"
set yrange [-0.377249:0.377249]
plot "estimate0.dat" using 1:($38-2*$24):($38+2*$24) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($38-2*$24):($38+2*$24) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:38 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:38 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.511111
set tmargin at screen 0.67
set title "error of dl/dt, link 2"
set ylabel "error (m/s)"
set yrange [-0.383474:0.383474]
plot "estimate0.dat" using 1:($39-2*$25):($39+2*$25) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($39-2*$25):($39+2*$25) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:39 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:39 with lines lw 1.5 lc rgb "#1f77b4" notitle
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.283333
set tmargin at screen 0.442222
set title "error of d, link 1"
set ylabel "error (m)"
set yrange [-0.0252501:0.0252501]
plot "estimate0.dat" using 1:($34-2*$20):($34+2*$20) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($34-2*$20):($34+2*$20) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:34 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:34 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.283333
set tmargin at screen 0.442222
set title "error of d, link 2"
set ylabel "error (m)"
set yrange [-0.0221216:0.0221216]
plot "estimate0.dat" using 1:($35-2*$21):($35+2*$21) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($35-2*$21):($35+2*$21) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:35 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:35 with lines lw 1.5 lc rgb "#1f77b4" notitle
set xlabel "t (s)"
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.0555556
set tmargin at screen 0.214444
set title "error of dd/dt, link 1"
set ylabel "error (m/s)"
set yrange [-0.333018:0.333018]
plot "estimate0.dat" using 1:($40-2*$26):($40+2*$26) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($40-2*$26):($40+2*$26) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:40 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:40 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.0555556
set tmargin at screen 0.214444
set title "error of dd/dt, link 2"
set ylabel "error (m/s)"
set yrange [-0.325176:0.325176]
plot "estimate0.dat" using 1:($41-2*$27):($41+2*$27) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($41-2*$27):($41+2*$27) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:41 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:41 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.02
set rmargin at screen 0.98
set bmargin at screen 0.935556
set tmargin at screen 0.957778
unset title
unset xlabel
unset ylabel
unset border
unset tics
unset grid
set xrange [0:1]
set yrange [0:1]
set key at screen 0.5,0.946667 center center horizontal noenhanced samplen 3
plot NaN with lines lw 1.5 lc rgb "#1f77b4" title "batch (±2σ)", NaN with lines lw 1.5 lc rgb "#d62728" title "online (±2σ)"
unset multiplot
unset output
reset

set terminal svg size 1200,900 font "DejaVu Sans,10" dynamic
set output "errors.svg"
set grid
set border lw 1
set style textbox opaque noborder
set multiplot title "Estimation errors against the truth"
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.738889
set tmargin at screen 0.897778
set title "error of l, link 1"
set ylabel "error (m)"
set yrange [-0.02393:0.02393]
plot "estimate0.dat" using 1:($32-2*$18):($32+2*$18) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($32-2*$18):($32+2*$18) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:32 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:32 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.738889
set tmargin at screen 0.897778
set title "error of l, link 2"
set ylabel "error (m)"
set yrange [-0.0213467:0.0213467]
plot "estimate0.dat" using 1:($33-2*$19):($33+2*$19) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($33-2*$19):($33+2*$19) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:33 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:33 with lines lw 1.5 lc rgb "#1f77b4" notitle
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.511111
set tmargin at screen 0.67
set title "error of dl/dt, link 1"
set ylabel "error (m/s)"
set yrange [-0.377249:0.377249]
plot "estimate0.dat" using 1:($38-2*$24):($38+2*$24) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($38-2*$24):($38+2*$24) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:38 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:38 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.511111
set tmargin at screen 0.67
set title "error of dl/dt, link 2"
set ylabel "error (m/s)"
set yrange [-0.383474:0.383474]
plot "estimate0.dat" using 1:($39-2*$25):($39+2*$25) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($39-2*$25):($39+2*$25) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:39 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:39 with lines lw 1.5 lc rgb "#1f77b4" notitle
unset xlabel
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.283333
set tmargin at screen 0.442222
set title "error of d, link 1"
set ylabel "error (m)"
set yrange [-0.0252501:0.0252501]
plot "estimate0.dat" using 1:($34-2*$20):($34+2*$20) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($34-2*$20):($34+2*$20) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:34 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:34 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.283333
set tmargin at screen 0.442222
set title "error of d, link 2"
set ylabel "error (m)"
set yrange [-0.0221216:0.0221216]
plot "estimate0.dat" using 1:($35-2*$21):($35+2*$21) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($35-2*$21):($35+2*$21) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:35 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:35 with lines lw 1.5 lc rgb "#1f77b4" notitle
set xlabel "t (s)"
set lmargin at screen 0.07
set rmargin at screen 0.485
set bmargin at screen 0.0555556
set tmargin at screen 0.214444
set title "error of dd/dt, link 1"
set ylabel "error (m/s)"
set yrange [-0.333018:0.333018]
plot "estimate0.dat" using 1:($40-2*$26):($40+2*$26) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($40-2*$26):($40+2*$26) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:40 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:40 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.565
set rmargin at screen 0.98
set bmargin at screen 0.0555556
set tmargin at screen 0.214444
set title "error of dd/dt, link 2"
set ylabel "error (m/s)"
set yrange [-0.325176:0.325176]
plot "estimate0.dat" using 1:($41-2*$27):($41+2*$27) with filledcurves fc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     "estimate1.dat" using 1:($41-2*$27):($41+2*$27) with filledcurves fc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     0 with lines lc rgb "#000000" dt 3 notitle, \
     "estimate1.dat" using 1:41 with lines lw 1.5 lc rgb "#d62728" notitle, \
     "estimate0.dat" using 1:41 with lines lw 1.5 lc rgb "#1f77b4" notitle
set lmargin at screen 0.02
set rmargin at screen 0.98
set bmargin at screen 0.935556
set tmargin at screen 0.957778
unset title
unset xlabel
unset ylabel
unset border
unset tics
unset grid
set xrange [0:1]
set yrange [0:1]
set key at screen 0.5,0.946667 center center horizontal noenhanced samplen 3
plot NaN with lines lw 1.5 lc rgb "#1f77b4" title "batch (±2σ)", NaN with lines lw 1.5 lc rgb "#d62728" title "online (±2σ)"
unset multiplot
unset output
reset
