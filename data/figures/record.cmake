# Records what `cradle plot` handed gnuplot for the README figures: the
# script (figures.gp) and the SHA-256 of each data file beside it
# (gnuplot_data.sha256, in `sha256sum -c` format). The readme_figures target
# runs this; tests/plot_test.cc (Plot.ReadmeFiguresAreCurrent) checks that
# the current code writes the same, which unlike the PNG bytes does not
# depend on the gnuplot, cairo or font versions.
#   cmake -DSCRIPT_DIR=<plot --script-dir> -DOUT=<data/figures> -P record.cmake
if(NOT SCRIPT_DIR OR NOT OUT)
  message(FATAL_ERROR "usage: cmake -DSCRIPT_DIR=DIR -DOUT=DIR -P record.cmake")
endif()
file(GLOB data RELATIVE ${SCRIPT_DIR} ${SCRIPT_DIR}/*.dat)
list(SORT data)
set(sums "")
foreach(name IN LISTS data)
  file(SHA256 ${SCRIPT_DIR}/${name} hash)
  string(APPEND sums "${hash}  ${name}\n")
endforeach()
file(WRITE ${OUT}/gnuplot_data.sha256 "${sums}")
configure_file(${SCRIPT_DIR}/figures.gp ${OUT}/figures.gp COPYONLY)
