// The studio's JSON API (tools/studio/studio.h). Requests that change files carry the
// X-Hairgraph-Studio header the server asks for.

async function answer(res) {
  const type = res.headers.get('Content-Type') || '';
  const body = type.includes('json') ? await res.json() : {};
  if (!res.ok) throw new Error(body.error || `${res.status} ${res.statusText}`);
  return body;
}

export const api = {
  capture: () => fetch('/api/capture').then(answer),
  build: () => fetch('/api/build').then(answer),
  startBuild: () =>
      fetch('/api/build', {method: 'POST', headers: {'X-Hairgraph-Studio': '1'}}).then(answer),
  strands: () => fetch('/api/strands').then(answer),
  guide: () => fetch('/api/guide.json').then(answer),
  putStrokes: (view, blob) => fetch(`/api/views/${view}/strokes`, {
                                method: 'PUT',
                                body: blob,
                                headers: {'Content-Type': 'image/png', 'X-Hairgraph-Studio': '1'}
                              }).then(answer),
  putPhoto: (view, blob) => fetch(`/api/views/${view}/photo`, {
                              method: 'PUT',
                              body: blob,
                              headers: {'Content-Type': 'image/jpeg', 'X-Hairgraph-Studio': '1'}
                            }).then(answer),
  /** URL of a view's picture (photo, strokes, overlay, strands), past the browser's cache. */
  url: (view, kind) => `/api/views/${view}/${kind}?t=${Date.now()}`,
};

/** Loads an image; resolves null when there is none (404). */
export function loadImage(src) {
  return new Promise((resolve) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = () => resolve(null);
    img.src = src;
  });
}
