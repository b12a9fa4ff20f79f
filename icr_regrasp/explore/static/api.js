// The JSON API client: one POST per question, a busy indicator for anything over 200 ms,
// and errors as Error objects carrying the server's one-line message.

let pending = 0, timer = null;
const busy = () => document.getElementById("busy");

function start() {
  pending += 1;
  if (pending === 1) timer = setTimeout(() => { busy().hidden = false; }, 200);
}
function stop() {
  pending = Math.max(0, pending - 1);
  if (pending === 0) { clearTimeout(timer); busy().hidden = true; }
}

// one user action made of several requests (a plan, then its check) shows one busy period
export const hold = start, release = stop;

export class ApiError extends Error {
  constructor(kind, message, status) { super(message); this.kind = kind; this.status = status; }
}

export async function call(route, body, { quiet = false } = {}) {
  if (!quiet) start();
  try {
    const res = await fetch(`/api/${route}`, {
      method: body === undefined ? "GET" : "POST",
      headers: body === undefined ? {} : { "Content-Type": "application/json" },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    let data = null;
    try { data = await res.json(); } catch (e) { data = null; }
    if (!res.ok) {
      const err = (data && data.error) || { type: "HTTPError", message: `HTTP ${res.status}` };
      throw new ApiError(err.type, err.message, res.status);
    }
    return data;
  } catch (e) {
    if (e instanceof ApiError) throw e;
    throw new ApiError("NetworkError", `the server did not answer (${e.message})`, 0);
  } finally {
    if (!quiet) stop();
  }
}
