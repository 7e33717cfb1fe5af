/*
 * report/plot.h: figures through gnuplot.
 *
 * A figure is a gnuplot script (without terminal/output lines) plus the
 * data files it reads.  mo_plot writes the script to a temporary file,
 * runs gnuplot with a PNG (pngcairo) terminal into a temporary image and
 * renames it into place, so a figure appears whole or not at all.  When
 * gnuplot is not installed, MO_EPLOT is returned with a notice and callers
 * skip the figure.
 */
#ifndef MORPHO_PLOT_H
#define MORPHO_PLOT_H

#include "base/error.h"
#include "morpho/hooks.h"

/** True if a gnuplot executable is on PATH. */
int mo_plot_available(void);

/**
 * Render script into png_path at width x height pixels.  The script runs in
 * the directory of png_path (data files are referenced relative to it).
 * What gnuplot prints on success (its warnings) goes to hooks' log.
 */
int mo_plot(const char *png_path, int width, int height, const char *script, const mo_hooks *hooks, mo_error *err);

#endif
