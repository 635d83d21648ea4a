# %% [markdown]
# # Wheat under a travelling boom, deposit by leaf rank, and drift against wind speed
#
# A notebook in the percent format: open it in Jupyter (with jupytext) or VS Code as a
# notebook, or run it as a plain script, as CI does:
#
#     python docs/notebooks/wheat_and_drift.py OUT_FOLDER
#
# It writes its figures (PNG) and the run's outputs into OUT_FOLDER (default
# `notebook-output`). Droplet counts are kept small so that it runs in about a minute on
# two cores with a test build; raise `DROPLETS` for figures to publish (the per-leaf
# warnings say when the counts are too low for a leaf).

# %%
import sys
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import dropcast

REPO = Path(__file__).resolve().parents[2]
OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "notebook-output")
OUT.mkdir(parents=True, exist_ok=True)
DROPLETS = 30_000

# %% [markdown]
# ## A wheat plot under a travelling boom
#
# The built-in wheat canopy (`scenes/wheat-canopy.toml`, 10 rows of BBCH 30 wheat) with its
# three nozzles put on a boom that travels along the rows at 2 m/s, 0.5 m above the ground,
# and sprays for the 1.5 s it takes to cross the plot. The scene is TOML text; its files are
# found from `scenes/`.

# %%
scene_text = (REPO / "scenes" / "wheat-canopy.toml").read_text()
scene_text = scene_text.replace('name = "wheat-canopy"', 'name = "wheat-travelling-boom"')
scene_text = scene_text.replace("spray_time_s = 0.05", "spray_time_s = 1.5")
for y in ("-0.5", "0.0", "0.5"):
    scene_text = scene_text.replace(
        f"position_m = [0.0, {y}, 0.75]", f'body = "boom"\nposition_m = [0.0, {y}, 0.0]'
    )
scene_text += """
[[bodies]]
name = "boom"
kind = "kinematic"
position_m = [-1.5, 0.0, 0.5]
velocity_m_s = [2.0, 0.0, 0.0]
"""
boom = dropcast.Scene.from_toml(scene_text, base=REPO / "scenes")
check = boom.check()
print("\n".join(check["lines"][:6]))

# %%
with warnings.catch_warnings():
    # Leaves hit by few simulated droplets are flagged; a notebook shows the ranks' sums.
    warnings.simplefilter("ignore")
    run = dropcast.run(boom, droplets=DROPLETS)
print(run)
run.save(OUT / "wheat-travelling-boom")
leaves = run.table("leaves")
leaves.head()

# %% [markdown]
# ## Deposit per leaf rank
#
# `ranks.csv`: deposit per unit of one-sided area by organ rank over every plant of the
# plot (`leaf1` is the youngest leaf of a shoot), and relative to `leaf1`.
#
# Where the model departs: in field dye trials on winter wheat the upper leaves receive at
# least as much per area as the ones below them; the built-in tables give the lower ranks
# too much (docs/src/canopies.md; filed as the wheat-canopy issue).

# %%
ranks = run.table("ranks")
ranks

# %%
blades = ranks[ranks["rank"].str.startswith("leaf")]
fig, ax = plt.subplots(figsize=(5, 3.5))
ax.barh(blades["rank"], blades["deposit_ul_per_cm2"], color="tab:green")
ax.invert_yaxis()
ax.set_xlabel("deposit (µL/cm², one side)")
ax.set_ylabel("leaf rank from the top")
ax.set_title("Wheat, travelling boom: deposit by rank")
fig.tight_layout()
fig.savefig(OUT / "deposit_by_rank.png", dpi=120)

# %% [markdown]
# ## Drift against wind speed
#
# The ISO 22866 drift trial of `scenes/drift-boom.toml`, swept over the wind speed at 2 m:
# one row per case with its settings as columns, and each case's drift curve (ground
# deposit downwind of the field's edge, % of the applied dose) in `.attrs["drift"]`.

# %%
cases = dropcast.sweep(
    REPO / "scenes" / "drift-boom.toml", {"air.wind.speed_m_s": [1.0, 2.0, 3.0, 5.0]}, droplets=DROPLETS
)
cases[["case", "air.wind.speed_m_s", "drift_5m_percent_of_dose", "drift_20m_percent_of_dose", "ground_percent"]]

# %%
curves = cases.attrs["drift"]
fig, ax = plt.subplots(figsize=(5, 3.5))
for _, case in cases.iterrows():
    curve = curves[curves["case"] == case["case"]]
    shown = curve[curve["deposit_percent_of_dose"] > 0]
    ax.plot(shown["distance_m"], shown["deposit_percent_of_dose"], marker="o", label=f"{case['air.wind.speed_m_s']:g} m/s")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("distance downwind of the field's edge (m)")
ax.set_ylabel("ground deposit (% of dose)")
ax.set_title("Drift curve against wind speed at 2 m")
ax.legend(title="wind")
fig.tight_layout()
fig.savefig(OUT / "drift_by_wind_speed.png", dpi=120)
print(f"figures in {OUT}")
