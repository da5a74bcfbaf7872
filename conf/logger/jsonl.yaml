# Plain files only: metrics.jsonl (one record per log step), metrics.csv, metrics.json.
wandb: false
console: false          # also print each record
