# startrack_svg: figures as SVG documents (axes, ticks, labels with units, titles), for the
# calibration report of `startrack calibrate --report`.
add_library(startrack_svg STATIC svg_figure.cpp)
target_link_libraries(startrack_svg PRIVATE startrack_warnings)
