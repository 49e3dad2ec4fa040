"""Draws docs/img/training_curves.svg from the log.csv files of `rph train` (no dependencies).

Usage: python3 docs/img/plot_training.py OUT.svg LABEL=RUN_DIR/log.csv[:BASELINE_DB] ...
Left panel: training loss (mean over each logging interval); right panel: validation PSNR with the
amplitude-discard baseline dashed.
"""
import sys

COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]


def read(path):
    rows = []
    with open(path) as f:
        next(f)
        for line in f:
            step, loss, val, _ = line.strip().split(",")
            rows.append((int(step), float(loss), float(val) if val else None))
    return rows


def panel(x0, y0, w, h, series, key, title, ylabel, baselines=None):
    out = []
    pts = [(s, v) for _, rows, _ in series for s, *vals in rows for v in [vals[key]] if v is not None]
    extra = [b for _, _, b in series if b is not None] if baselines else []
    xs = [p[0] for p in pts] + [0]
    ys = [p[1] for p in pts] + extra
    xmax, ymin, ymax = max(xs), min(ys), max(ys)
    pad = 0.05 * (ymax - ymin or 1)
    ymin, ymax = ymin - pad, ymax + pad
    sx = lambda s: x0 + w * s / xmax
    sy = lambda v: y0 + h - h * (v - ymin) / (ymax - ymin)
    out.append(f'<rect x="{x0}" y="{y0}" width="{w}" height="{h}" fill="none" stroke="#888"/>')
    out.append(f'<text x="{x0 + w / 2}" y="{y0 - 8}" text-anchor="middle" font-size="14">{title}</text>')
    out.append(f'<text x="{x0 + w / 2}" y="{y0 + h + 34}" text-anchor="middle" font-size="12">step</text>')
    out.append(f'<text x="{x0 - 48}" y="{y0 + h / 2}" font-size="12" transform="rotate(-90 {x0 - 48} {y0 + h / 2})" text-anchor="middle">{ylabel}</text>')
    for i in range(5):
        v = ymin + (ymax - ymin) * i / 4
        out.append(f'<text x="{x0 - 4}" y="{sy(v) + 4}" text-anchor="end" font-size="10">{v:.3g}</text>')
        s = xmax * i / 4
        out.append(f'<text x="{sx(s)}" y="{y0 + h + 16}" text-anchor="middle" font-size="10">{s:.0f}</text>')
    for i, (label, rows, base) in enumerate(series):
        c = COLOURS[i % len(COLOURS)]
        p = [(sx(s), sy(vals[key])) for s, *vals in rows if vals[key] is not None]
        if base is not None and baselines:
            p = [(sx(0), sy(base))] + p
            out.append(f'<line x1="{x0}" x2="{x0 + w}" y1="{sy(base)}" y2="{sy(base)}" stroke="{c}" stroke-dasharray="5,4"/>')
        out.append('<polyline fill="none" stroke="%s" stroke-width="2" points="%s"/>' % (c, " ".join(f"{a:.1f},{b:.1f}" for a, b in p)))
        out.append(f'<text x="{x0 + 8}" y="{y0 + 16 + 15 * i}" font-size="12" fill="{c}">{label}</text>')
    return out


def main():
    out_path, specs = sys.argv[1], sys.argv[2:]
    series = []
    for spec in specs:
        label, rest = spec.split("=", 1)
        path, _, base = rest.partition(":")
        series.append((label, read(path), float(base) if base else None))
    svg = ['<svg xmlns="http://www.w3.org/2000/svg" width="900" height="340" font-family="sans-serif">',
           '<rect width="900" height="340" fill="white"/>']
    svg += panel(70, 40, 340, 240, series, 0, "training loss (L1, colour-balanced)", "loss")
    svg += panel(530, 40, 340, 240, series, 1, "validation PSNR (dashed: amplitude discard)", "dB", baselines=True)
    svg.append("</svg>")
    with open(out_path, "w") as f:
        f.write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main()
