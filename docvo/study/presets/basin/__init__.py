"""``basin``: frequency of convergence against rotation, translation and combined perturbation size
for DOC (paper's single rate), DOC with a separate translation rate, DOC with more iterations, and
DOC+; plus where the energy's own minimum lies.  ``cell``: the work of one (scene, seed) cell;
``report``: the outputs from the cells."""
