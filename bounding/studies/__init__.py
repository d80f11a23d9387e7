"""The studies built on the models: the paper's figures (figures, figure_io), Fig. 8 of fore/hind asymmetry
(asymmetry_figure), the design atlases on Dask and Zarr (atlas, atlas_store, atlas_plot) and the parallel
sweeps the figures use (sweep)."""
