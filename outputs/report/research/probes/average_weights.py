"""average_weights.py OUT.zip IN1.zip IN2.zip ...: an SB3 model whose policy weights are the mean of the inputs' (the rest from IN1)."""
import io, sys, zipfile, torch
out, ins = sys.argv[1], sys.argv[2:]
states = [torch.load(io.BytesIO(zipfile.ZipFile(p).read("policy.pth")), map_location="cpu") for p in ins]
avg = {k: (sum(s[k].double() for s in states) / len(states)).to(states[0][k].dtype) if states[0][k].is_floating_point()
       else states[0][k] for k in states[0]}
buf = io.BytesIO(); torch.save(avg, buf)
with zipfile.ZipFile(ins[0]) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
    for item in src.infolist():
        dst.writestr(item, buf.getvalue() if item.filename == "policy.pth" else src.read(item.filename))
print(out, "mean of", len(ins), "keys", len(avg))
