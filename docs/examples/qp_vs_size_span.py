# %% [markdown]
# # Steady shear strength against size span, from finished studies
#
# A notebook in the percent format: Jupyter (with jupytext), VS Code and Spyder run it cell by
# cell; `python3 docs/examples/qp_vs_size_span.py STUDY... --out qp.png` runs it whole.
# It reads each study's steady-state results from a granular-server with the Python client
# (`clients/python`, docs/python-client.md) and plots q/p and the solid fraction against the
# size span S, one line per study, with error bars: the standard deviation over the seeds of
# each S, or the steady window's own when a study has one seed.

# %% [markdown]
# In a notebook, set the studies (and the server) in the cell below; as a script, they come
# from the command line.

# %%
STUDIES = []    # e.g. ["st-0123456789abcdef", "st-fedcba9876543210"]
SERVER = None   # HOST:PORT; None: $GRANULAR_SERVER, else 127.0.0.1:50051
OUT = "qp_vs_size_span.png"

# %%
import argparse
import pathlib
import statistics
import sys

IN_NOTEBOOK = "ipykernel" in sys.modules
# The source tree's copy of the client, when it is not pip-installed; from a notebook the
# repository is taken to be the working folder or one above it.
here = pathlib.Path.cwd() if IN_NOTEBOOK else pathlib.Path(__file__).resolve().parent
for folder in [here, *here.parents]:
    if (folder / "clients" / "python" / "granular_client").is_dir():
        sys.path.insert(0, str(folder / "clients" / "python"))
        break
import granular_client as gc  # noqa: E402

parser = argparse.ArgumentParser(description="q/p and solid fraction against S")
parser.add_argument("studies", nargs="*" if IN_NOTEBOOK else "+", help="study ids (st-...)")
parser.add_argument("--server", help="HOST:PORT (default $GRANULAR_SERVER or 127.0.0.1:50051)")
parser.add_argument("--out", help="figure file (PNG, SVG, PDF); default " + OUT)
args = parser.parse_args([] if IN_NOTEBOOK else None)
studies = args.studies or STUDIES
server = args.server or SERVER
out = args.out or OUT
if not studies:
    raise SystemExit("no study given: set STUDIES above, or pass study ids")

# %% [markdown]
# ## The results, one row per run
# `results_dataframe` needs pandas; `results` gives the same as plain dicts.

# %%
client = gc.Client(server)
curves = {}
for study_id in studies:
    record = client.study(study_id)
    by_span = {}
    for r in client.results(study_id):
        by_span.setdefault(r["size_span"], []).append(r)
    rows = []
    for span in sorted(by_span):
        runs = by_span[span]
        qp = [r["q_over_p"]["mean"] for r in runs]
        nu = [r["solid_fraction"]["mean"] for r in runs]
        # Over seeds when there are several; the steady window's spread with one.
        qp_err = statistics.stdev(qp) if len(qp) > 1 else runs[0]["q_over_p"]["std"]
        nu_err = statistics.stdev(nu) if len(nu) > 1 else runs[0]["solid_fraction"]["std"]
        rows.append((span, statistics.fmean(qp), qp_err, statistics.fmean(nu), nu_err, len(runs)))
    label = f"case {record['study']['case']}: {record['study']['name'] or study_id}"
    curves[label] = rows
    print(f"{study_id}  {label}")
    print("     S      q/p      ±   solid fr.      ±  seeds")
    for span, qp, qp_err, nu, nu_err, n in rows:
        print(f"  {span:<4g}  {qp:7.4f}  {qp_err:6.4f}  {nu:9.4f}  {nu_err:6.4f}  {n:5d}")
client.close()

# %% [markdown]
# ## The figure

# %%
import matplotlib  # noqa: E402

if not IN_NOTEBOOK:
    matplotlib.use("Agg")  # a file, no window, when run as a script
import matplotlib.pyplot as plt  # noqa: E402

fig, (ax_qp, ax_nu) = plt.subplots(1, 2, figsize=(9, 3.6), constrained_layout=True)
for label, rows in curves.items():
    spans = [r[0] for r in rows]
    ax_qp.errorbar(spans, [r[1] for r in rows], yerr=[r[2] for r in rows], marker="o",
                   capsize=3, label=label)
    ax_nu.errorbar(spans, [r[3] for r in rows], yerr=[r[4] for r in rows], marker="o",
                   capsize=3, label=label)
ax_qp.set(xlabel="size span S", ylabel="steady q/p", title="shear strength")
ax_nu.set(xlabel="size span S", ylabel="steady solid fraction", title="solid fraction")
for ax in (ax_qp, ax_nu):
    ax.grid(alpha=0.3)
ax_qp.legend(fontsize="small")
fig.savefig(out, dpi=120)
print(f"wrote {out}")
