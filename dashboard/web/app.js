// The dashboard's page: picks the view for the path and shows the server it reads.
import { api, el, errorBox } from './util.js';
import { studiesPage, studyPage, runPage, comparePage, statusPage } from './pages.js';

async function main() {
  const root = document.getElementById('page');
  const path = location.pathname;
  const params = new URLSearchParams(location.search);
  api('/api/status').then((s) => { document.getElementById('server').textContent = `server ${s.server}`; })
    .catch(() => {});
  let m;
  try {
    if (path === '/' || path === '') await studiesPage(root, params);
    else if ((m = path.match(/^\/studies\/([^/]+)$/))) await studyPage(root, decodeURIComponent(m[1]), params);
    else if ((m = path.match(/^\/runs\/([^/]+)$/))) await runPage(root, decodeURIComponent(m[1]), params);
    else if (path === '/compare') await comparePage(root, params);
    else if (path === '/status') await statusPage(root, params);
    else root.replaceChildren(el('p', { class: 'error' }, `No page ${path}`));
  } catch (error) {
    root.replaceChildren(errorBox(error));
  }
  root.dataset.state = 'ready';
}

main();
