# The plain files, plus wandb. Offline unless mode is changed (no account or network needed);
# sync later with `wandb sync <run dir>/wandb/offline-run-*`.
wandb: true
mode: offline           # offline | online | disabled
project: gac
console: false
