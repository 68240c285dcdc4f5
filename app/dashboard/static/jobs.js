// Live job progress: poll the dashboard's JSON endpoint (the session cookie authenticates it)
// for every job still queued or running; reload once one finishes so its results appear.
(function () {
  const TERMINAL = ["succeeded", "failed", "cancelled"];
  const rows = Array.from(document.querySelectorAll("tr.job"))
    .filter((row) => !TERMINAL.includes(row.dataset.status));
  async function poll(row) {
    const response = await fetch(`/dashboard/jobs/${row.dataset.job}.json`, { credentials: "same-origin" });
    if (!response.ok) return true;
    const job = await response.json();
    row.dataset.status = job.status;
    row.querySelector(".status").textContent = job.status;
    row.querySelector("progress").value = job.progress;
    row.querySelector(".pct").textContent = `${Math.round(100 * job.progress)} %`;
    row.querySelector(".message").textContent = job.error || job.message;
    return TERMINAL.includes(job.status);
  }
  async function loop() {
    const done = await Promise.all(rows.map((row) => poll(row).catch(() => false)));
    if (done.some(Boolean)) { window.location.reload(); return; }
    setTimeout(loop, 1000);
  }
  if (rows.length) setTimeout(loop, 500);
})();
