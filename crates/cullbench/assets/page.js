// Sortable tables, zoomable images, and the self-check that the browser test reads (report/html.rs).
function sortTable(th){var t=th.closest('table'),i=Array.prototype.indexOf.call(th.parentNode.children,th);
var b=t.tBodies[0],rows=Array.prototype.slice.call(b.rows),asc=th.dataset.asc!=='1';th.dataset.asc=asc?'1':'0';
function key(r){var c=r.cells[i],v=c.dataset.v!==undefined?c.dataset.v:c.textContent.trim();var n=parseFloat(v);return isNaN(n)?v.toLowerCase():n}
rows.sort(function(x,y){var a=key(x),c=key(y);return (a<c?-1:a>c?1:0)*(asc?1:-1)});rows.forEach(function(r){b.appendChild(r)})}
document.querySelectorAll('table.sortable th').forEach(function(th){th.addEventListener('click',function(){sortTable(th)})});
document.querySelectorAll('img.zoom').forEach(function(im){im.addEventListener('click',function(){im.classList.toggle('big')})});
window.addEventListener('load',function(){var bad=[],charts=document.querySelectorAll('svg.chart'),imgs=document.images;
charts.forEach(function(s,k){var ok=false;s.querySelectorAll('.mark').forEach(function(m){var r=m.getBBox();if(r.width>0||r.height>0)ok=true});
if(!ok)bad.push('chart '+k+' ('+(s.getAttribute('aria-label')||'')+') drew nothing')});
Array.prototype.forEach.call(imgs,function(im){if(!(im.complete&&im.naturalWidth>0))bad.push('image '+im.alt+' did not decode');
if(!/^data:/.test(im.getAttribute('src')||''))bad.push('image '+im.alt+' is not inline')});
var fetched=performance.getEntriesByType('resource');if(fetched.length)bad.push(fetched.length+' resources fetched');
bad=bad.concat(window.__errors.map(function(e){return 'script error: '+e}));
bad=bad.concat(window.__blocked.map(function(e){return 'blocked by the content security policy: '+e}));
var scripts=document.scripts.length;if(scripts!==2)bad.push(scripts+' script elements (the page has 2 of its own)');
document.querySelectorAll('*').forEach(function(el){Array.prototype.forEach.call(el.attributes,function(a){var n=a.name.toLowerCase(),v=a.value.replace(/\s/g,'').toLowerCase();
if(n.indexOf('on')===0)bad.push('element '+el.tagName+' has a handler attribute '+n);
if(/^(javascript|vbscript):/.test(v))bad.push('element '+el.tagName+' has a script address in '+n)})});
var foreign=document.querySelectorAll('iframe,object,embed,form,base,link,meta[http-equiv=refresh]');
if(foreign.length)bad.push(foreign.length+' foreign elements ('+foreign[0].tagName+')');
document.body.setAttribute('data-selfcheck',bad.length?'fail: '+bad.join('; '):'ok charts='+charts.length+' images='+imgs.length)});
