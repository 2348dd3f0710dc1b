# %% [markdown]
# # A sweep's heat map with pandas
#
# Loads a Monte Carlo sweep as a DataFrame (`multilift_mj.load_sweep`: one row per run,
# one column per swept key and per metric), groups it by cell and draws the study's
# mean position error as a heat map: wind speed (rows) by the other swept key (columns),
# unstable runs counted as 1000 m as in tables.md (SPEC §5). Make a sweep first, e.g.
#
#     multilift sweep hover_mc_cable_angle --grid wind.speed_mps=4,8,12 --seeds 5 --workers 2
#
# then run the cells below in an editor that knows `# %%` cells (VS Code, Spyder,
# Jupyter through jupytext), or as a script:
#
#     python examples/sweep_heatmap.py [SWEEP_DIR] [OUT.png]

# %%
import sys

import matplotlib.pyplot as plt

import multilift_mj

sweep_dir = sys.argv[1] if len(sys.argv) > 1 else "renders/sweeps/hover_mc_cable_angle"
out_png = sys.argv[2] if len(sys.argv) > 2 else "pos_err_heatmap.png"
df = multilift_mj.load_sweep(sweep_dir)
print(df.head())

# %% One value per cell: the mean over the replicates that ran (failed runs left out).
keys = df.attrs["grid_keys"]  # the swept keys, in grid order
rows = "wind.speed_mps" if "wind.speed_mps" in keys else keys[0]
cols = next((k for k in keys if k != rows), None)
ok = df[df.status == "ok"]
ok = ok.assign(pos_err=ok.mean_pos_err_m.where(ok.stability_code < 1, 1000.0))  # unstable counts as 1000
if cols is None:  # one swept key: a single column
    table = ok.groupby(rows).pos_err.mean().to_frame("all")
else:  # more than two keys: the first other key as columns, the rest averaged over
    table = ok.pivot_table(index=rows, columns=cols, values="pos_err", aggfunc="mean")
print(table.round(3))

# %% The heat map.
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
im = ax.imshow(table.to_numpy(), origin="lower", aspect="auto", cmap="viridis")
ax.set_xticks(range(table.shape[1]), [str(v) for v in table.columns])
ax.set_yticks(range(table.shape[0]), [str(v) for v in table.index])
ax.set_xlabel(cols or "")
ax.set_ylabel(rows)
fig.colorbar(im, label="mean position error (m)")
fig.savefig(out_png, dpi=110)
print(f"wrote {out_png}")
